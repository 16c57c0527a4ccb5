"""The twin of one cell: a family's compiled model, its physics data, and handles on robots and objects.

The model is compiled once per family and reused across tasks; `reset` puts a task's objects in place."""

from __future__ import annotations

import math
import time
from collections.abc import Iterable
from dataclasses import dataclass

import mujoco
import numpy as np

from sim.errors import CodedError, ErrorCode, TimedOut, UnknownName
from sim.families.bodies import CableEnd, Hinged, Welded
from sim.families.family import Family
from sim.geometry import compose, quat_from_yaw, relative_pose
from sim.handles import BodyKind, ObjectHandle, ObstacleHandle, RobotHandle, movable_of_body, object_handles
from sim.scene import build_model, weld_name
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose, TaskSpec

SETTLE_STEPS = 100  # physics steps every reset takes at least
MAX_SETTLE_S = 3.0  # [s] longest a submitted scene may take to come to rest
REST_SPEED = 0.005  # [m/s] an object slower than this (and turning slower than REST_SPIN) is at rest
REST_SPIN = 0.1  # [rad/s]
PENETRATION_TOL = 0.005  # [m] deeper overlap of an object with anything at submission refuses the scene
MOVED_TOL = 0.005  # [m] settling that moves an object further than this is reported
GRASP_TOL = 0.015  # [m] a weld closes only with the end effector this near the object's grasp point
GRIPPER_CLOSED, GRIPPER_OPEN = 1.0, 0.0  # gripper actuator ctrl (sim/robots)


@dataclass(frozen=True)
class Settling:
    """How a reset scene came to rest: it is planned on the settled poses, which `moved` reports where they
    differ from the submitted ones; a scene whose objects interpenetrated or never came to rest is refused."""

    time_s: float  # simulated settling time [s]
    moved: dict[str, float]  # object -> distance settling moved it [m], if more than MOVED_TOL
    penetrating: tuple[tuple[str, str, float], ...] = ()  # (object, other body, depth [m]) at submission
    still_moving: tuple[str, ...] = ()  # objects not at rest after MAX_SETTLE_S
    family_refusal: str | None = None  # why the family refuses the settled scene (Family.refusal)
    start_collisions: tuple[tuple[str, str], ...] = ()  # what robots at the task's start state touch

    @property
    def code(self) -> ErrorCode | None:
        """The error code of a refused scene."""
        if self.refusal is None:
            return None
        return ErrorCode.START_STATE_IN_COLLISION if self.start_collisions else ErrorCode.INVALID_REQUEST

    @property
    def refusal(self) -> str | None:
        """Why the scene cannot be planned, naming the objects; None if it can."""
        if self.start_collisions:
            pairs = ", ".join(f"{a}-{b}" for a, b in self.start_collisions)
            return f"the start state is in collision: {pairs}"
        if self.penetrating:
            pairs = ", ".join(f"{a} and {b} by {depth * 100:.1f} cm" for a, b, depth in self.penetrating)
            return f"the scene is refused: objects interpenetrate ({pairs})"
        if self.still_moving:
            return (f"the scene is refused: {', '.join(self.still_moving)} did not come to rest within "
                    f"{MAX_SETTLE_S:g} s")
        if self.family_refusal:
            return f"the scene is refused: {self.family_refusal}"
        return None


@dataclass(frozen=True)
class GraspRefusal:
    """A weld the twin would not close: the end effector was not at the object."""

    agent: str
    obj: str
    distance: float  # [m] from the end-effector site to the object's grasp point

    def message(self) -> str:
        return (f"Grasp failed: {self.agent}'s gripper closed {self.distance:.3f} m from {self.obj}'s grasp point "
                f"(at most {GRASP_TOL:g} m)")


@dataclass(frozen=True)
class Snapshot:
    """Everything execution changes: the integration state and the weld poses and contact bits it sets."""

    state: np.ndarray
    eq_data: np.ndarray
    contype: np.ndarray
    conaffinity: np.ndarray


class Twin:
    """A family's model plus the physics data of the task being run in it."""

    def __init__(self, family: Family) -> None:
        self.family = family
        self.model = build_model(family)
        self.data = mujoco.MjData(self.model)
        self.robots = {a.name: RobotHandle.build(self.model, a) for a in family.agents}
        self.objects: dict[str, ObjectHandle] = object_handles(self.model, family)
        self.obstacles = {n: ObstacleHandle.build(self.model, n) for n in family.obstacle_names}
        self.welds = {(o, a.name): self.model.equality(weld_name(o, a.name)).id
                      for o in family.movable for a in family.agents}
        self.slices: dict[str, slice] = {}
        start = 0
        for a in family.agents:
            n = len(self.robots[a.name].joint_names)
            self.slices[a.name] = slice(start, start + n)
            start += n
        self.qadr = np.concatenate([self.robots[a.name].qadr for a in family.agents])
        self.ctrl_ids = np.concatenate([self.robots[a.name].ctrl for a in family.agents])
        self.lo = np.concatenate([self.robots[a.name].lo for a in family.agents])
        self.hi = np.concatenate([self.robots[a.name].hi for a in family.agents])
        self.home = np.concatenate([self.robots[a.name].home for a in family.agents])
        self.vmax = np.concatenate([self.robots[a.name].vmax for a in family.agents])
        self.amax = np.concatenate([self.robots[a.name].amax for a in family.agents])
        # The limits the timing keeps to: vmax and amax scaled by the task's scaling factors (set at reset); the
        # validator holds every plan to vmax and amax themselves.
        self.vlim, self.alim = self.vmax, self.amax
        self.deadline: float | None = None  # epoch [s] by which the task must be planned (allowed_planning_time)
        self.joint_names = [n for a in family.agents for n in self.robots[a.name].joint_names]
        # A position servo lags a set point moving at v by (joint damping + actuator kv) / kp [s] times v; the
        # set point leads by as much (velocity feed-forward), so the joint follows the trajectory itself.
        self.dofadr = dofs = np.concatenate([self.robots[a.name].dofadr for a in family.agents])
        kp, kv = self.model.actuator_gainprm[self.ctrl_ids, 0], -self.model.actuator_biasprm[self.ctrl_ids, 2]
        self.servo_lead = (self.model.dof_damping[dofs] + kv) / kp
        self.body_names = [self.model.body(b).name for b in range(self.model.nbody)]
        self._movable_of_body = movable_of_body(self.model, self.objects)
        robot_bodies = set().union(*(r.bodies for r in self.robots.values()))
        m = self.model
        # Contact bits: robots 1, everything else 1|2. A grasped object drops to bit 2 only, so it no longer
        # collides with robots (its weld holds it) but still rests on and hits everything else.
        self._world_geoms = [g for g in range(m.ngeom)
                             if m.geom_contype[g] and m.geom_bodyid[g] not in robot_bodies]
        self._object_geoms = {name: [g for g in self._world_geoms if m.geom_bodyid[g] == h.body]
                              for name, h in self.objects.items()}
        # A cable's end is ghosted with its whole cable (every link body of it), and welded at a point.
        self._point_welds = set()
        for b in family.bodies:
            if isinstance(b, CableEnd) and b.cable is not None:
                self._object_geoms[b.name] = [g for g in self._world_geoms
                                              if self._movable_of_body.get(int(m.geom_bodyid[g])) == b.cable]
            if isinstance(b, CableEnd):
                self._point_welds.add(b.name)
        self.task: TaskSpec | None = None

    @property
    def held(self) -> dict[str, str | None]:
        """Which object each agent's active weld holds."""
        out: dict[str, str | None] = {a.name: None for a in self.family.agents}
        for (obj, agent), eq in self.welds.items():
            if self.data.eq_active[eq]:
                out[agent] = obj
        return out

    def ghost(self, obj: str, on: bool) -> None:
        """Switch contacts between `obj` and the robots off (while grasped or held) or back on."""
        bits = 2 if on else 3
        for g in self._object_geoms[obj]:
            self.model.geom_contype[g] = self.model.geom_conaffinity[g] = bits

    def reset(self, task: TaskSpec) -> Settling:
        """Robots home, grippers open, welds off, objects at the task's poses, obstacles where the task puts
        them, hinged bodies at their angles, tools welded to their robots, then physics until every object is at
        rest (at least SETTLE_STEPS, at most MAX_SETTLE_S)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        m.geom_contype[self._world_geoms] = m.geom_conaffinity[self._world_geoms] = 3
        start = self.start_of(task)
        d.qpos[self.qadr] = start
        d.ctrl[self.ctrl_ids] = start
        self.vlim, self.alim = self.vmax * task.scaling[0], self.amax * task.scaling[1]
        for r in self.robots.values():
            if r.gripper is not None:
                d.ctrl[r.gripper] = GRIPPER_OPEN
        d.eq_active[:] = 0
        for name, pose in task.objects.items():
            h = self.objects[name]
            d.qpos[h.qadr:h.qadr + 3] = pose.position
            d.qpos[h.qadr + 3:h.qadr + 7] = quat_from_yaw(pose.yaw)
        self._place_obstacles(task.obstacles)
        self._place_bodies()
        mujoco.mj_forward(m, d)
        penetrating = self._penetrations()
        steps = self.family.shape_at_reset(m, d, task)
        max_steps = steps + int(MAX_SETTLE_S / m.opt.timestep)
        # Settling is measured from where the submission put each object, or where the family's reset physics
        # left it (a curved cable): that motion is the task's, not settling's.
        origin = {name: (d.xpos[self.objects[name].body].copy() if steps else np.array(pose.position))
                  for name, pose in task.objects.items()}
        while steps < max_steps:
            mujoco.mj_step(m, d)
            steps += 1
            if steps >= SETTLE_STEPS and steps % 10 == 0 and not self.moving():
                break
        self.task = task
        moved = {}
        for name in task.objects:
            dist = math.dist(origin[name], d.xpos[self.objects[name].body])
            if dist > MOVED_TOL:
                moved[name] = round(dist, 4)
        return Settling(round(steps * m.opt.timestep, 4), moved, penetrating, tuple(self.moving()),
                        self.family.refusal(self.state()))

    def on_time(self) -> None:
        """Raise TimedOut once the task's deadline has passed: planning stops whatever stage it is in."""
        if self.deadline is not None and time.time() > self.deadline:
            raise TimedOut(f"the allowed planning time ran out {time.time() - self.deadline:.2f} s ago")

    def start_of(self, task: TaskSpec) -> np.ndarray:
        """The robots' joints where the task starts: home, or the task's start state; one outside a robot's
        joint ranges or of another length is an invalid request."""
        q = self.home.copy()
        for robot, joints in task.start.items():
            if robot not in self.slices:
                raise UnknownName("robot", robot, list(self.slices))
            sl = self.slices[robot]
            names = self.joint_names[sl]
            if len(joints) != len(names):
                raise CodedError(f"start_state.{robot}: {len(joints)} joint positions for its {len(names)} joints "
                                 f"({', '.join(names)})", ErrorCode.INVALID_REQUEST)
            for name, v, lo, hi in zip(names, joints, self.lo[sl], self.hi[sl], strict=True):
                if not lo <= v <= hi:
                    raise CodedError(f"start_state.{robot}: {name} = {v:g} is outside its range [{lo:g}, {hi:g}]",
                                     ErrorCode.INVALID_REQUEST)
            q[sl] = joints
        return q

    def _place_obstacles(self, poses: dict[str, ObjectPose]) -> None:
        """Each obstacle at the task's pose, or where `build` put it when the task names none."""
        m, d = self.model, self.data
        unknown = sorted(set(poses) - set(self.obstacles))
        if unknown:
            raise UnknownName("obstacle", unknown[0], list(self.obstacles))
        for name, h in self.obstacles.items():
            pose = poses.get(name)
            if h.mocap >= 0:
                d.mocap_pos[h.mocap] = pose.position if pose else m.body_pos[h.body]
                d.mocap_quat[h.mocap] = quat_from_yaw(pose.yaw) if pose else m.body_quat[h.body]
            elif pose is not None:
                d.qpos[h.qadr:h.qadr + 3] = pose.position
                d.qpos[h.qadr + 3:h.qadr + 7] = quat_from_yaw(pose.yaw)

    def _place_bodies(self) -> None:
        """Hinged bodies at their reset angles; welded tools at their pose in the tcp frame, welded, ghosted and
        with the gripper closed on them (the robots must already be at home)."""
        m, d = self.model, self.data
        if not self.family.bodies:
            return
        for b in self.family.bodies:
            h = self.objects[b.name]
            if isinstance(b, Hinged):
                d.qpos[h.qadr] = b.angle
        mujoco.mj_kinematics(m, d)
        for b in self.family.bodies:
            if not isinstance(b, Welded):
                continue
            h, r = self.objects[b.name], self.robots[b.agent]
            p, quat = compose(d.xpos[r.tcp_body], d.xquat[r.tcp_body], np.array(b.p_tcp), np.array(b.quat_tcp))
            d.qpos[h.qadr:h.qadr + 3] = p
            d.qpos[h.qadr + 3:h.qadr + 7] = quat
            mujoco.mj_kinematics(m, d)
            self._weld(b.agent, b.name)
            self.ghost(b.name, True)
            if r.gripper is not None:
                d.ctrl[r.gripper] = GRIPPER_CLOSED

    def moving(self, names: Iterable[str] | None = None) -> list[str]:
        """The objects (of `names`, default all) not at rest."""
        d = self.data
        out = []
        for name in self.objects if names is None else names:
            h = self.objects[name]
            if h.kind is BodyKind.FREE:
                moving = bool(np.linalg.norm(d.qvel[h.dofadr:h.dofadr + 3]) > REST_SPEED
                              or np.linalg.norm(d.qvel[h.dofadr + 3:h.dofadr + 6]) > REST_SPIN)
            else:
                moving = bool(h.kind is BodyKind.HINGE and abs(d.qvel[h.dofadr]) > REST_SPIN)
            if moving:
                out.append(name)
        return out

    def _penetrations(self) -> tuple[tuple[str, str, float], ...]:
        """Objects overlapping anything deeper than PENETRATION_TOL, deepest contact per pair."""
        m, d = self.model, self.data
        objects = {h.body: name for name, h in self.objects.items()}
        deepest: dict[tuple[str, str], float] = {}
        for i in range(d.ncon):
            c = d.contact[i]
            if c.dist > -PENETRATION_TOL:
                continue
            b1, b2 = int(m.geom_bodyid[c.geom[0]]), int(m.geom_bodyid[c.geom[1]])
            if b1 not in objects and b2 not in objects:
                continue
            if b1 not in objects:
                b1, b2 = b2, b1
            names = (objects[b1], self.entity_name(b2))
            pair = (min(names), max(names)) if b2 in objects else names  # two objects: in name order
            deepest[pair] = max(deepest.get(pair, 0.0), round(-float(c.dist), 4))
        return tuple((a, b, depth) for (a, b), depth in sorted(deepest.items()))

    def snapshot(self) -> Snapshot:
        """What `restore` needs to undo an execution exactly (a step that failed in physics)."""
        m, d = self.model, self.data
        state = np.empty(mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_INTEGRATION))
        mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
        return Snapshot(state, m.eq_data.copy(), m.geom_contype.copy(), m.geom_conaffinity.copy())

    def restore(self, snap: Snapshot) -> None:
        m, d = self.model, self.data
        mujoco.mj_setState(m, d, snap.state, mujoco.mjtState.mjSTATE_INTEGRATION)
        m.eq_data[:] = snap.eq_data
        m.geom_contype[:] = snap.contype
        m.geom_conaffinity[:] = snap.conaffinity
        mujoco.mj_forward(m, d)

    def q(self) -> np.ndarray:
        """All robots' planning joints, in agent order."""
        return self.data.qpos[self.qadr].copy()

    def grasp(self, agent: str, obj: str) -> GraspRefusal | None:
        """Weld `obj` to the agent's tcp where it is now, so switching the weld on moves nothing; refused when
        the end effector is further than GRASP_TOL from the object's grasp point (a weld holds from anywhere)."""
        state = self.state()
        p_grasp = np.array(self.family.grasp_point(state, agent, obj))
        distance = float(np.linalg.norm(state.ee[agent][0] - p_grasp))
        if distance > GRASP_TOL:
            return GraspRefusal(agent, obj, round(distance, 4))
        self._weld(agent, obj)
        return None

    def _weld(self, agent: str, obj: str) -> None:
        """Switch on the weld of `obj` to the agent's tcp at their present relative pose."""
        m, d = self.model, self.data
        tcp, body = self.robots[agent].tcp_body, self.objects[obj].body
        eq = self.welds[(obj, agent)]
        # A weld keeps body2 (tcp) at relpose in body1's (the object's) frame.
        p, q = relative_pose(d.xpos[body], d.xquat[body], d.xpos[tcp], d.xquat[tcp])
        m.eq_data[eq, 0:3] = 0.0
        m.eq_data[eq, 3:6] = p
        m.eq_data[eq, 6:10] = q
        m.eq_data[eq, 10] = 0.0 if obj in self._point_welds else 1.0  # torque scale: 0 holds at a point
        d.eq_active[eq] = 1

    def release(self, agent: str, obj: str) -> None:
        self.data.eq_active[self.welds[(obj, agent)]] = 0

    def state(self) -> SceneState:
        """Object poses and contacts (bodies named by their root), held objects, end-effector poses."""
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        touching: dict[str, set[str]] = {name: set() for name in self.objects}
        body_to_obj = self._movable_of_body
        for i in range(d.ncon):
            c = d.contact[i]
            if c.dist > 1e-3:
                continue
            b1, b2 = m.geom_bodyid[c.geom[0]], m.geom_bodyid[c.geom[1]]
            n1, n2 = self.entity_name(b1), self.entity_name(b2)
            if b1 in body_to_obj:
                touching[body_to_obj[b1]].add(n2)
            if b2 in body_to_obj:
                touching[body_to_obj[b2]].add(n1)
        objects = {name: ObjectState(d.xpos[h.body].copy(), d.xquat[h.body].copy(), frozenset(touching[name]),
                                     float(d.qpos[h.qadr]) if h.kind is BodyKind.HINGE else None)
                   for name, h in self.objects.items()}
        ee = {}
        for agent, r in self.robots.items():
            quat = np.empty(4)
            mujoco.mju_mat2Quat(quat, d.site_xmat[r.ee_site])
            ee[agent] = (d.site_xpos[r.ee_site].copy(), quat)
        obstacles = {}
        for name, h in self.obstacles.items():
            p, quat = (d.mocap_pos[h.mocap], d.mocap_quat[h.mocap]) if h.mocap >= 0 else (
                d.qpos[h.qadr:h.qadr + 3], d.qpos[h.qadr + 3:h.qadr + 7])
            obstacles[name] = ObjectState(p.copy(), quat.copy(), frozenset())
        return SceneState(objects, self.held, ee, obstacles, self.task.constraints if self.task else ())

    def entity_name(self, body: int) -> str:
        """The name a reason uses for a body: the agent for robot bodies, the movable body it is (part of),
        else the root body's name."""
        name = self.body_names[body]
        for agent in self.robots.values():
            if body in agent.bodies:
                return agent.agent.name
        if body in self._movable_of_body:
            return self._movable_of_body[body]
        root = self.model.body_rootid[body]
        return self.body_names[root] if root else name or "world"
