"""Collision checking, IK, motion planning and weld grasps on a real cell."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.execution import execute
from sim.families.pack_grocery.layout import item_top
from sim.geometry import quat_from_yaw
from sim.ik import IKStatus, solve_ik
from sim.motion import DENSE_STEP, MotionStatus, first_collision, plan_motion
from sim.plan import GraspEvent, Trajectory


def _bob_into_table(twin) -> np.ndarray:
    """The Panda turned toward the table (joint1) and bent down into it (joint2)."""
    q = twin.q()
    s = twin.slices["Bob"].start
    q[s + 1], q[s + 2] = 1.57, 1.2
    return q


def _cell(cell_of, name="sort_cubes", seed=0):
    cell = cell_of(name)
    cell.reset(cell.family.sample(seed))
    cell.checker.sync()
    return cell


def test_home_is_free_and_a_lowered_arm_names_the_table(cell_of) -> None:
    cell = _cell(cell_of)
    ch, twin = cell.checker, cell.twin
    allowed = ch.allowed({}, {})
    assert ch.collisions(twin.q(), allowed) == []
    q = _bob_into_table(twin)
    pairs = ch.collisions(q, allowed)
    assert ("Bob", "table") in pairs
    assert not ch.is_free(q, allowed)


def test_grasp_target_contact_is_allowed_only_for_the_grasping_robot(cell_of) -> None:
    cell = _cell(cell_of, "pack_grocery")
    ch, twin = cell.checker, cell.twin
    state = twin.state()
    top = item_top(state, "apple")
    quat = quat_from_yaw(0.0)
    rng = np.random.default_rng(0)
    # Press the gripper 3 cm into the apple: a contact the grasp allowance must cover.
    target = top - np.array([0, 0, 0.03])
    res = solve_ik(ch, "Alice", target, [quat, quat_from_yaw(math.pi / 2)], twin.q(),
                   ch.allowed({}, {"Alice": {"apple"}}), rng)
    assert res.status is IKStatus.SOLVED
    assert ch.collisions(res.q, ch.allowed({}, {"Alice": {"apple"}})) == []
    assert ("Alice", "apple") in ch.collisions(res.q, ch.allowed({}, {"Bob": {"apple"}}))


def test_ik_reaches_the_target_within_joint_limits(cell_of) -> None:
    cell = _cell(cell_of)
    ch, twin = cell.checker, cell.twin
    rng = np.random.default_rng(1)
    for agent, p in (("Alice", (-0.8, 0.5, 0.3)), ("Bob", (0.0, 0.45, 0.3)), ("Chad", (0.9, 0.55, 0.35))):
        res = solve_ik(ch, agent, np.array(p), [quat_from_yaw(0.3)], twin.q(), ch.allowed({}, {}), rng)
        assert res.status is IKStatus.SOLVED, agent
        ch.set_configuration(res.q)
        r = twin.robots[agent]
        np.testing.assert_allclose(ch.data.site_xpos[r.ee_site], p, atol=1.5e-3)
        z_axis = ch.data.site_xmat[r.ee_site].reshape(3, 3)[:, 2]
        assert z_axis[2] > 0.999  # tool points down
        sl = twin.slices[agent]
        assert np.all(res.q[sl] >= r.lo) and np.all(res.q[sl] <= r.hi)
        others = np.setdiff1d(np.arange(len(res.q)), np.arange(sl.start, sl.stop))
        np.testing.assert_array_equal(res.q[others], twin.q()[others])


def test_motion_plan_around_an_obstacle_is_densely_collision_free(cell_of) -> None:
    cell = _cell(cell_of)
    ch, twin = cell.checker, cell.twin
    allowed = ch.allowed({}, {})
    rng = np.random.default_rng(2)
    # Bob swings from one side of its reach to the other, down near the plates.
    a = solve_ik(ch, "Bob", np.array([-0.45, 0.35, 0.3]), [quat_from_yaw(0)], twin.q(), allowed, rng)
    b = solve_ik(ch, "Bob", np.array([0.45, 0.35, 0.3]), [quat_from_yaw(0)], twin.q(), allowed, rng)
    assert a and b
    result = plan_motion(ch, a.q, [b.q], allowed, rng=np.random.default_rng(0))
    assert result.status is MotionStatus.EXACT
    np.testing.assert_array_equal(result.path[0], a.q)
    np.testing.assert_array_equal(result.path[-1], b.q)
    assert first_collision(ch, result.path, allowed, 0.0, None, DENSE_STEP / 2) is None


def test_motion_to_a_colliding_goal_is_an_invalid_goal_naming_bodies(cell_of) -> None:
    cell = _cell(cell_of)
    ch, twin = cell.checker, cell.twin
    q_goal = _bob_into_table(twin)
    result = plan_motion(ch, twin.q(), [q_goal], ch.allowed({}, {}), rng=np.random.default_rng(0))
    assert result.status is MotionStatus.INVALID_GOAL
    assert ("Bob", "table") in result.collisions


def test_weld_grasp_lifts_the_object_without_a_jump(cell_of) -> None:
    cell = _cell(cell_of)
    ch, twin = cell.checker, cell.twin
    state = twin.state()
    cube = "blue_square"  # on panel6 in seed 0: Chad's
    p_cube = state.objects[cube].position
    allowed = ch.allowed({}, {"Chad": {cube}})
    rng = np.random.default_rng(3)
    grasp = solve_ik(ch, "Chad", p_cube + [0, 0, 0.04], [quat_from_yaw(0), quat_from_yaw(math.pi / 2)],
                     twin.q(), allowed, rng)
    lift = solve_ik(ch, "Chad", p_cube + [0, 0, 0.25], [quat_from_yaw(0), quat_from_yaw(math.pi / 2)],
                    grasp.q, allowed, rng)
    assert grasp and lift
    path = np.array([twin.q(), grasp.q, lift.q])
    traj = Trajectory(list(twin.joint_names), np.array([0.0, 3.0, 5.0]), path, [GraspEvent(1, "Chad", cube, True)])
    execute(twin, traj)
    assert twin.held["Chad"] == cube
    mujoco.mj_forward(twin.model, twin.data)
    after = twin.state().objects[cube].position
    assert after[2] - p_cube[2] > 0.18  # lifted with the tool
    np.testing.assert_allclose(after[:2], p_cube[:2], atol=0.02)  # no jump sideways when the weld went on
