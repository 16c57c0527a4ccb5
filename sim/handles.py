"""Indices of a family's robots, movable bodies and obstacles in its compiled model, each found by name once."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import mujoco
import numpy as np

from sim.errors import MecoError
from sim.families.bodies import CableEnd, Hinged
from sim.families.family import AgentSpec, Family
from sim.robots import robot_model


@dataclass(frozen=True)
class RobotHandle:
    """Indices of one agent's robot in the model: planning joints (rail first, if it has one), actuators,
    sites, bodies."""

    agent: AgentSpec
    joint_names: tuple[str, ...]  # prefixed
    qadr: np.ndarray
    dofadr: np.ndarray
    ctrl: np.ndarray  # actuator ids driving the planning joints
    gripper: int | None
    ee_site: int
    tcp_body: int
    bodies: frozenset[int]
    ee_bodies: frozenset[int]
    lo: np.ndarray
    hi: np.ndarray
    home: np.ndarray
    vmax: np.ndarray  # joint velocity limits [rad/s, m/s]
    amax: np.ndarray  # joint acceleration limits [rad/s^2, m/s^2]
    rail: bool  # the first planning joint is a rail along world x

    @classmethod
    def build(cls, model: mujoco.MjModel, agent: AgentSpec) -> RobotHandle:
        robot = robot_model(agent.robot, agent.rail)
        p = agent.prefix
        names = tuple(p + j for j in robot.joint_names)
        jids = [model.joint(n).id for n in names]
        bodies = frozenset(b for b in range(model.nbody) if model.body(b).name.startswith(p))
        return cls(
            agent=agent,
            joint_names=names,
            qadr=np.array([model.jnt_qposadr[j] for j in jids]),
            dofadr=np.array([model.jnt_dofadr[j] for j in jids]),
            ctrl=np.array([model.actuator(n).id for n in names]),
            gripper=model.actuator(p + robot.gripper_actuator).id if robot.gripper_actuator else None,
            ee_site=model.site(p + robot.ee_site).id,
            tcp_body=model.body(p + robot.tcp_body).id,
            bodies=bodies,
            ee_bodies=frozenset(model.body(p + b).id for b in robot.ee_bodies),
            lo=np.array([model.jnt_range[j][0] for j in jids]),
            hi=np.array([model.jnt_range[j][1] for j in jids]),
            home=np.array(robot.home, dtype=float),
            vmax=np.array(robot.vmax, dtype=float),
            amax=np.array(robot.amax, dtype=float),
            rail=robot.rail is not None,
        )


class BodyKind(enum.Enum):
    FREE = "free"  # a free joint: 7 qpos (position, quaternion), 6 dofs
    HINGE = "hinge"  # a hinge joint: 1 qpos (the angle), 1 dof
    LINK = "link"  # no joint of its own (a cable's end): placed by physics only


@dataclass(frozen=True)
class ObjectHandle:
    """A movable body: its joint's first qpos and dof (-1 for a link)."""

    name: str
    body: int
    kind: BodyKind
    qadr: int
    dofadr: int

    @classmethod
    def build(cls, model: mujoco.MjModel, name: str, link: bool = False) -> ObjectHandle:
        body = model.body(name)
        if link:
            return cls(name, body.id, BodyKind.LINK, -1, -1)
        if body.jntnum[0] != 1:
            raise MecoError(f"movable body {name} must have exactly one joint, it has {body.jntnum[0]}")
        jnt = int(body.jntadr[0])
        kinds = {int(mujoco.mjtJoint.mjJNT_FREE): BodyKind.FREE, int(mujoco.mjtJoint.mjJNT_HINGE): BodyKind.HINGE}
        kind = kinds.get(int(model.jnt_type[jnt]))
        if kind is None:
            raise MecoError(f"movable body {name} has a joint that is neither free nor a hinge")
        return cls(name, body.id, kind, int(model.jnt_qposadr[jnt]), int(model.jnt_dofadr[jnt]))


def object_handles(model: mujoco.MjModel, family: Family) -> dict[str, ObjectHandle]:
    """Every movable body of the family, the task's objects first; hinged bodies must be on a hinge."""
    links = {b.name for b in family.bodies if isinstance(b, CableEnd)}
    out = {name: ObjectHandle.build(model, name, name in links) for name in family.movable}
    for b in family.bodies:
        if isinstance(b, Hinged) and out[b.name].kind is not BodyKind.HINGE:
            raise MecoError(f"hinged body {b.name} has no hinge joint")
    return out


def movable_of_body(model: mujoco.MjModel, objects: dict[str, ObjectHandle]) -> dict[int, str]:
    """Every body that is a movable body or part of one (a door's handle), and that movable body's name."""
    own = {h.body: name for name, h in objects.items()}
    out = {}
    for body in range(model.nbody):
        b = body
        while b and b not in own:
            b = int(model.body_parentid[b])
        if b:
            out[body] = own[b]
    return out


@dataclass(frozen=True)
class ObstacleHandle:
    """An obstacle a task places: a mocap body (index into mocap_pos) or a free joint's first qpos."""

    name: str
    body: int
    mocap: int  # -1: a free body
    qadr: int  # -1: a mocap body

    @classmethod
    def build(cls, model: mujoco.MjModel, name: str) -> ObstacleHandle:
        body = model.body(name)
        mocap = int(model.body_mocapid[body.id])
        if mocap >= 0:
            return cls(name, body.id, mocap, -1)
        handle = ObjectHandle.build(model, name)
        if handle.kind is not BodyKind.FREE:
            raise MecoError(f"obstacle {name} must be a mocap body or have a free joint")
        return cls(name, body.id, -1, handle.qadr)
