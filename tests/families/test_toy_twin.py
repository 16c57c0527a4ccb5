"""The twin with what the toy family declares: robots without a rail, a tool welded at reset, a hinged lid, an
obstacle a task places, one object held by two robots, and (a variant of it) a cable's end."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from sim.collision import Held, hinge_angle
from sim.families.bodies import CableEnd
from sim.families.common import hand_rules
from sim.geometry import relative_pose
from sim.handles import BodyKind
from sim.ik import IKStatus, solve_ik
from sim.plan import Action, Step
from sim.robots import ROBOTS, robot_model
from sim.runner import Cell
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose, TaskSpec
from tests.families.toy import CAP_BELOW_TCP, POST_DEFAULT, POST_HALF, Toy
from worker.engine.engine import _same_task
from worker.engine.similarity import point_mapping

pytestmark = pytest.mark.usefixtures("toy_registered")


def _with_post(spec: TaskSpec, x: float, y: float, z: float = 0.15 + POST_HALF[2]) -> TaskSpec:
    return TaskSpec(spec.family, spec.objects, {"post": ObjectPose((x, y, z))}, spec.constraints)


def test_robots_asked_for_without_their_rails_plan_and_reach_on_a_fixed_base(toy: Cell) -> None:
    twin = toy.twin
    assert [n.split("/")[1] for n in twin.joint_names][:2] == ["shoulder_pan", "shoulder_lift"]
    assert not any(n.endswith("/rail") for n in twin.joint_names) and len(twin.joint_names) == 6 + 7
    assert not twin.robots["Alice"].rail and not twin.robots["Bob"].rail
    with pytest.raises(KeyError):
        twin.model.joint("alice/rail")
    # Bolted down: the static base links do not collide with the first moving link, and IK reaches a block.
    assert toy.checker.collisions(twin.q(), toy.checker.allowed()) == []
    state = twin.state()
    goal = np.array(toy.family.grasp_point(state, "Alice", "block_b"))
    toy.checker.sync()
    allowed = toy.checker.allowed(toy.checker.held, {"Alice": {"block_b"}})
    res = solve_ik(toy.checker, "Alice", goal, [state.ee["Alice"][1]], twin.q(), allowed,
                   np.random.default_rng(0), toy.checker.held)
    assert res.status is IKStatus.SOLVED
    toy.checker.set_configuration(res.q)
    assert np.linalg.norm(toy.checker.data.site_xpos[twin.robots["Alice"].ee_site] - goal) < 2e-3


def test_the_cap_is_welded_to_bob_from_reset_and_carried_by_the_checker(toy: Cell) -> None:
    twin = toy.twin
    state = twin.state()
    assert state.held == {"Alice": None, "Bob": "cap"} and state.holder("cap") == "Bob"
    below_tcp = state.ee["Bob"][0] - np.array([0.0, 0.0, CAP_BELOW_TCP])
    assert np.linalg.norm(state.objects["cap"].position - below_tcp) < 2e-3
    for _ in range(500):  # a second of physics: the weld holds it where it was put
        mujoco.mj_step(twin.model, twin.data)
    assert np.linalg.norm(twin.state().objects["cap"].position - below_tcp) < 3e-3
    checker = toy.checker
    checker.sync()
    assert set(checker.held) == {"Bob"} and checker.held["Bob"].obj == "cap"
    q = twin.q()
    q[twin.slices["Bob"].start] += 0.4  # Bob turns his first joint: the cap goes with his tcp
    checker.set_configuration(q)
    tcp = checker.data.xpos[twin.robots["Bob"].tcp_body]
    cap = checker.data.xpos[twin.objects["cap"].body]
    assert np.linalg.norm(cap - (tcp - np.array([0.0, 0.0, CAP_BELOW_TCP]))) < 2e-3
    assert np.linalg.norm(cap - below_tcp) > 0.1


def test_the_hinged_lid_reports_its_angle_and_turns_with_a_tcp_that_holds_it(toy: Cell) -> None:
    twin = toy.twin
    lid = twin.state().objects["lid"]
    assert abs(lid.angle) < 0.02 and "chest" in lid.touching
    h = twin.objects["lid"]
    twin.data.qpos[h.qadr] = 0.6
    assert twin.state().objects["lid"].angle == pytest.approx(0.6)
    twin.reset(toy.family.sample(0))
    assert abs(twin.state().objects["lid"].angle) < 0.02
    # The closed-form hinge turn: a grasp point rotated by 0.5 rad about the hinge is found again.
    checker = toy.checker
    checker.sync()
    m, d = checker.model, checker.data
    edge = np.array([0.0, -0.12, 0.0125])  # the lid's front top edge, in its frame
    d.qpos[h.qadr] = 0.5
    mujoco.mj_kinematics(m, d)
    target = d.xpos[h.body] + d.xmat[h.body].reshape(3, 3) @ edge
    d.qpos[h.qadr] = 0.0
    mujoco.mj_kinematics(m, d)
    assert hinge_angle(m, d, h, edge, target) == pytest.approx(0.5, abs=1e-6)
    # Held by Bob's tcp, the lid turns with it in the checker.
    q = twin.q()
    checker.set_configuration(q, {})
    tcp = twin.robots["Bob"].tcp_body
    p, quat = relative_pose(d.xpos[tcp], d.xquat[tcp], d.xpos[h.body], d.xquat[h.body])
    held = {"Bob": Held("lid", p, quat)}
    q[twin.slices["Bob"].start + 3] += 0.3
    checker.set_configuration(q, held)
    angle = float(d.qpos[h.qadr])
    assert abs(angle) > 0.01

    def gap(a: float) -> float:
        d.qpos[h.qadr] = a
        mujoco.mj_kinematics(m, d)
        grasp = d.xpos[h.body] + d.xmat[h.body].reshape(3, 3) @ held["Bob"].p_obj_tcp
        return float(np.linalg.norm(grasp - d.xpos[tcp]))

    assert gap(angle) <= min(gap(angle - 0.02), gap(angle + 0.02))


def test_an_obstacle_is_placed_from_the_task_seen_by_the_checker_and_compared(toy: Cell) -> None:
    twin, family = toy.twin, toy.family
    spec = family.sample(0)
    post = twin.obstacles["post"].mocap
    np.testing.assert_allclose(twin.data.mocap_pos[post][:2], POST_DEFAULT)
    state = twin.state()
    p_ee = state.ee["Alice"][0]
    toy.reset(_with_post(spec, p_ee[0], p_ee[1] - 0.02, p_ee[2]))  # in the way of Alice's gripper
    np.testing.assert_allclose(twin.data.mocap_pos[post], (p_ee[0], p_ee[1] - 0.02, p_ee[2]))
    toy.checker.sync()
    assert ("Alice", "post") in toy.checker.collisions(twin.q(), toy.checker.allowed())
    toy.reset(spec)
    np.testing.assert_allclose(twin.data.mocap_pos[post][:2], POST_DEFAULT)
    ref = _with_post(spec, 0.5, 0.25)
    assert point_mapping(family, ref, _with_post(spec, 0.51, 0.25)).similar
    far = point_mapping(family, ref, _with_post(spec, 0.6, 0.25))
    assert not far.similar and far.reason == "obstacle post moved by 0.100 m"
    assert point_mapping(family, ref, spec).reason == "different obstacles"
    fam = toy.family
    assert not _same_task(fam, ref, _with_post(spec, 0.5001, 0.25))
    assert _same_task(fam, ref, _with_post(spec, 0.5, 0.25))


class RegionToy(Toy):
    """The toy, comparing its post by the side of the table it stands on."""

    def obstacle_region(self, name: str, pose: ObjectPose) -> str:
        return "left" if pose.position[0] < 0.0 else "right"


def test_a_family_may_compare_obstacles_by_region() -> None:
    family = RegionToy()
    spec = family.sample(0)
    assert point_mapping(family, _with_post(spec, 0.2, 0.25), _with_post(spec, 0.5, 0.25)).similar
    across = point_mapping(family, _with_post(spec, 0.2, 0.25), _with_post(spec, -0.1, 0.25))
    assert not across.similar and across.reason == "obstacle post moved from right to left"


def test_an_object_may_be_held_by_two_robots_only_if_the_family_says_so() -> None:
    still = ObjectState(np.zeros(3), np.array([1.0, 0, 0, 0]), frozenset({"table"}))
    held = SceneState({"rope": still}, {"Alice": "rope", "Bob": None}, {})
    second = Step({"Alice": Action("WAIT"), "Bob": Action("PICK", "rope")})
    assert hand_rules(held, second, ("rope",)) == ["Bob can't PICK rope, it is held by Alice"]
    assert hand_rules(held, second, ("rope",), two_handed=("rope",)) == []
    free = SceneState({"rope": still}, {"Alice": None, "Bob": None}, {})
    both = Step({"Alice": Action("PICK", "rope"), "Bob": Action("PICK", "rope")})
    assert hand_rules(free, both, ("rope",)) == ["Bob and Alice can't both PICK rope"]
    assert hand_rules(free, both, ("rope",), two_handed=("rope",)) == []
    two = SceneState({"rope": still}, {"Alice": "rope", "Bob": "rope"}, {})
    assert two.holder("rope") == "Alice" and two.holders("rope") == ("Alice", "Bob")


def test_the_checker_carries_an_object_two_robots_hold_with_the_first_and_allows_both(toy: Cell) -> None:
    checker, twin = toy.checker, toy.twin
    checker.sync()
    q = twin.q()
    checker.set_configuration(q, {})
    alice_tcp = twin.robots["Alice"].tcp_body
    below = np.array([0.0, 0.0, -0.1])
    held = {"Alice": Held("cap", below, np.array([1.0, 0, 0, 0])), "Bob": checker.held["Bob"]}
    checker.set_configuration(q, held)
    d = checker.data
    np.testing.assert_allclose(d.xpos[twin.objects["cap"].body], d.xpos[alice_tcp] + d.xmat[alice_tcp].reshape(3, 3)
                               @ below, atol=1e-9)
    allowed = checker.allowed(held)
    cap = checker.object_entity["cap"]
    for agent in ("Alice", "Bob"):
        assert allowed[checker.arm_entity[agent], cap] and allowed[checker.ee_entity[agent], cap]


class CableToy(Toy):
    """The toy with a short two-link cable on the table, whose end link is declared a cable's end."""

    bodies = (*Toy.bodies, CableEnd("cable_end"))

    def build(self, spec: mujoco.MjSpec) -> None:
        super().build(spec)
        capsule = dict(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.008, 0.03, 0], quat=[0.7071068, 0, 0.7071068, 0],
                       mass=0.02, rgba=[0.8, 0.2, 0.2, 1])
        root = spec.worldbody.add_body(name="cable", pos=[0.45, 0.65, 0.16])
        root.add_freejoint(name="cable")
        root.add_geom(**capsule)
        end = root.add_body(name="cable_end", pos=[0.07, 0, 0])
        end.add_joint(name="cable_bend", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], damping=0.01)
        end.add_geom(**capsule)


def test_a_cable_end_is_reported_and_weldable_but_placed_by_physics_only() -> None:
    cell = Cell(CableToy())
    cell.reset(cell.family.sample(0))
    twin, checker = cell.twin, cell.checker
    h = twin.objects["cable_end"]
    assert h.kind is BodyKind.LINK and h.qadr == -1
    assert ("cable_end", "Alice") in twin.welds and "cable_end" in cell.family.movable
    end = twin.state().objects["cable_end"]
    np.testing.assert_allclose(end.position, twin.data.xpos[h.body])
    assert end.angle is None and "table" in end.touching
    checker.sync()
    before = checker.data.xpos[h.body].copy()
    q = twin.q()
    q[twin.slices["Alice"].start] += 0.5
    checker.set_configuration(q, {"Alice": Held("cable_end", np.zeros(3), np.array([1.0, 0, 0, 0]))})
    np.testing.assert_allclose(checker.data.xpos[h.body], before)


@pytest.mark.parametrize("key", sorted(ROBOTS))
def test_every_robot_model_comes_without_its_rail_on_request(key: str) -> None:
    robot = robot_model(key, rail=False)
    assert robot.rail is None and robot.joint_names == ROBOTS[key].arm_joint_names
    assert robot.home == ROBOTS[key].home[1:] and robot.without_rail() is robot

    class Bolted(Toy):
        agents = (dataclasses.replace(Toy.agents[0], robot=key), Toy.agents[1])

    cell = Cell(Bolted())
    cell.reset(cell.family.sample(0))
    twin = cell.twin
    assert len(twin.robots["Alice"].joint_names) == len(robot.joint_names) and not twin.robots["Alice"].rail
    assert cell.checker.collisions(twin.q(), cell.checker.allowed()) == []  # the fixed base is no self-contact
    for _ in range(250):
        mujoco.mj_step(twin.model, twin.data)
    assert np.abs(twin.q() - twin.home).max() < 0.01
