"""The plan validator and the twin's physics checks: a plan is checked exactly as stored, a weld closes only at
its object, objects nobody handles stay put, and a submitted scene is settled (or refused) before planning."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sim.execution import SHOVE_TOL, execute
from sim.families import ALL
from sim.plan import WAIT, Action, Plan, Step, Trajectory
from sim.seeds import Seeds
from sim.task import ObjectPose, TaskSpec
from sim.twin import GRASP_TOL, MOVED_TOL
from sim.validate import validate_plan


def _moved(spec: TaskSpec, name: str, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> TaskSpec:
    x, y, z = spec.objects[name].position
    return dataclasses.replace(spec, objects={**spec.objects,
                                              name: ObjectPose((x + dx, y + dy, z + dz), spec.objects[name].yaw)})


@pytest.fixture(scope="module")
def pack_plan(cells) -> tuple[TaskSpec, Plan]:  # noqa: ANN001
    from sim.families import load
    from sim.runner import Cell

    cell = cells.setdefault("pack_grocery", Cell(load("pack_grocery")))
    spec = cell.family.sample(0)
    outcome = cell.run_expert(spec, 0)
    assert outcome.success, outcome.reason
    return spec, outcome.plan


@pytest.mark.parametrize("family", sorted(ALL))
def test_an_expert_plan_passes_as_stored_and_read_back(cell_of, family: str) -> None:
    cell = cell_of(family)
    spec = cell.family.sample(1)
    outcome = cell.run_expert(spec, 1)
    assert outcome.success, outcome.reason
    verdict = validate_plan(cell, spec, Plan.from_dict(outcome.plan.to_dict()))
    assert verdict.ok, verdict.summary()
    assert verdict.steps_checked == len(outcome.plan.steps) and verdict.sim_time_s > 0


def test_a_grasp_away_from_its_object_names_step_robot_and_object(cell_of, pack_plan) -> None:
    spec, plan = pack_plan
    # Seed 0: Bob picks the apple in step 1; on a scene with the apple 5 cm further along x his weld is refused.
    assert plan.steps[0].actions["Bob"].obj == "apple"
    verdict = validate_plan(cell_of("pack_grocery"), _moved(spec, "apple", dx=0.05), plan)
    assert not verdict.valid
    first = verdict.reasons[0]
    assert (first.step, first.reason.kind, first.reason.agent, first.reason.obj) == (1, "grasp", "Bob", "apple")
    assert "Bob's gripper closed 0.05" in first.reason.message and "apple's grasp point" in first.reason.message


def test_the_twin_refuses_a_weld_with_the_gripper_away_from_the_object(cell_of) -> None:
    cell = cell_of("sort_cubes")
    cell.reset(cell.family.sample(0))
    refusal = cell.twin.grasp("Chad", "blue_square")  # Chad's gripper is at home, far above the cube
    assert refusal is not None and refusal.distance > GRASP_TOL
    assert (refusal.agent, refusal.obj) == ("Chad", "blue_square")
    assert cell.twin.held["Chad"] is None


def _drag(cell, agent: str, dx: float) -> Trajectory:  # noqa: ANN001
    """The agent's rail moved by dx [m] from where the robots stand, nothing else."""
    q0 = cell.twin.q()
    q1 = q0.copy()
    q1[cell.twin.slices[agent].start] += dx
    return Trajectory(list(cell.twin.joint_names), np.array([0.0, 1.5]), np.array([q0, q1]))


def _drag_step(cell, traj: Trajectory) -> Step:  # noqa: ANN001
    ee = {a: tuple(round(float(v), 3) for v in p) for a, (p, _) in cell.twin.state().ee.items()}
    return Step({"Alice": Action("PLACE", "bread", "bin_front_left", path=(ee["Alice"],) * 4),
                 "Bob": Action(WAIT, path=(ee["Bob"],) * 4)}, trajectory=traj)


def test_a_carried_item_through_another_names_the_carrier_and_the_item(cell_of, pack_plan) -> None:
    spec, plan = pack_plan
    cell = cell_of("pack_grocery")
    # Seed 0: Alice picks the bread (x -0.07) in step 1; the cereal stands 22 cm further along -x.
    assert plan.steps[0].actions["Alice"].obj == "bread"
    cell.reset(spec)
    assert cell.run_step(plan.steps[0], Seeds(0)).ok
    dragged = _drag_step(cell, _drag(cell, "Alice", -0.3))
    verdict = validate_plan(cell, spec, Plan([plan.steps[0], dragged]))
    first = verdict.reasons[0]
    assert (first.step, first.reason.kind, first.reason.agent, first.reason.obj) == (2, "collision", "Alice", "cereal")
    assert "bread carried by Alice" in first.reason.message


def test_physics_refuses_a_shove_of_an_object_nobody_handles(cell_of, pack_plan) -> None:
    spec, plan = pack_plan
    cell = cell_of("pack_grocery")
    cell.reset(spec)
    assert cell.run_step(plan.steps[0], Seeds(0)).ok
    before = cell.twin.state().objects["cereal"].position
    trace = execute(cell.twin, _drag(cell, "Alice", -0.3))  # physics only: no kinematic check in the way
    [fault] = trace.faults
    assert (fault.kind, fault.agent, fault.obj) == ("physics", "Alice", "cereal")
    assert "cereal was pushed" in fault.message and "Alice (carrying bread)" in fault.message
    moved = np.linalg.norm(cell.twin.state().objects["cereal"].position - before)
    assert SHOVE_TOL <= moved < 0.05  # stopped at the first look past the tolerance


def test_a_restored_twin_is_the_twin_before_the_refused_step(cell_of, pack_plan) -> None:
    """What run_step does when physics refuses a step: the state it began from comes back exactly."""
    spec, plan = pack_plan
    cell = cell_of("pack_grocery")
    cell.reset(spec)
    assert cell.run_step(plan.steps[0], Seeds(0)).ok
    d = cell.twin.data
    before = (d.qpos.copy(), d.qvel.copy(), d.ctrl.copy(), d.eq_active.copy(), cell.twin.model.eq_data.copy(),
              cell.twin.model.geom_contype.copy(), d.time)
    snap = cell.twin.snapshot()
    assert execute(cell.twin, _drag(cell, "Alice", -0.3)).faults
    assert not np.allclose(d.qpos, before[0])
    cell.twin.restore(snap)
    after = (d.qpos, d.qvel, d.ctrl, d.eq_active, cell.twin.model.eq_data, cell.twin.model.geom_contype, d.time)
    for x, y in zip(before, after, strict=True):
        np.testing.assert_array_equal(x, y)


def test_a_floating_object_is_settled_and_reported(cell_of) -> None:
    cell = cell_of("pack_grocery")
    spec = _moved(cell.family.sample(0), "apple", dz=0.15)
    settling = cell.reset(spec)
    assert settling.refusal is None and set(settling.moved) == {"apple"}
    assert settling.moved["apple"] == pytest.approx(0.15, abs=0.01)
    rest = cell.twin.state().objects["apple"].position
    assert rest[2] == pytest.approx(cell.family.sample(0).objects["apple"].position[2], abs=MOVED_TOL)


def test_interpenetrating_objects_are_refused_by_name(cell_of) -> None:
    cell = cell_of("sort_cubes")
    spec = cell.family.sample(0)
    blue = spec.objects["blue_square"]
    x, y, z = blue.position
    inside = dataclasses.replace(spec, objects={**spec.objects,
                                                "pink_polygon": ObjectPose((x + 0.02, y, z + 0.01), 0.0)})
    refusal = cell.reset(inside).refusal
    assert refusal is not None and "blue_square and pink_polygon" in refusal and "interpenetrate" in refusal


def test_an_expert_scene_needs_no_settling(cell_of) -> None:
    for family in sorted(ALL):
        cell = cell_of(family)
        for seed in range(3):
            settling = cell.reset(cell.family.sample(seed))
            assert settling.refusal is None and settling.moved == {}, (family, seed, settling)


def test_a_carried_object_may_rest_on_a_support_but_not_sink_into_it(cell_of, pack_plan) -> None:
    """Dragged through a table or a plate, a held object blocks the arm in physics (the wrist then lags and
    shoves what it passes): the checker lets it only rest on a support, as it does when just picked."""
    spec, plan = pack_plan
    cell = cell_of("pack_grocery")
    cell.reset(spec)
    assert cell.run_step(plan.steps[0], Seeds(0)).ok  # Alice holds the bread, resting on the table
    ch = cell.checker
    ch.sync()
    allowed = ch.allowed()
    q = cell.twin.q()
    assert ("bread", "table") not in ch.collisions(q, allowed)
    sunk = q.copy()
    sunk[cell.twin.slices["Alice"].start + 2] += 0.03  # Alice's shoulder lift: the bread goes down
    ch.set_configuration(sunk)
    assert ("bread", "table") in ch.collisions(sunk, allowed)


def _step_with(plan: Plan, i: int, traj: Trajectory) -> Plan:
    steps = list(plan.steps)
    steps[i] = dataclasses.replace(steps[i], trajectory=traj)
    return Plan(steps)


def _fastest_joint(cell, traj: Trajectory) -> tuple[str, str]:  # noqa: ANN001
    """The robot and joint that come nearest their velocity limit in `traj`."""
    j = int(np.argmax(np.max(np.abs(np.diff(traj.q, axis=0)) / np.diff(traj.t)[:, None], axis=0) / cell.twin.vmax))
    return next(a for a, sl in cell.twin.slices.items() if sl.start <= j < sl.stop), cell.twin.joint_names[j]


def test_a_point_with_its_predecessors_time_is_refused(cell_of, pack_plan) -> None:
    spec, plan = pack_plan
    traj = Plan.from_dict(plan.to_dict()).steps[0].trajectory
    traj.t[5] = traj.t[4]
    verdict = validate_plan(cell_of("pack_grocery"), spec, _step_with(plan, 0, traj))
    assert not verdict.valid and verdict.reasons[0].step == 1
    assert "times must increase strictly: point 5" in verdict.reasons[0].reason.message


@pytest.mark.parametrize("rates", ["as served", "removed"])
def test_a_step_run_twice_as_fast_is_refused_naming_robot_and_joint(cell_of, pack_plan, rates: str) -> None:
    """Times divided by 2.04 (a served step compressed), its velocities left as served or removed: the positions
    move faster than the limits allow, whatever the plan states."""
    spec, plan = pack_plan
    cell = cell_of("pack_grocery")
    traj = Plan.from_dict(plan.to_dict()).steps[0].trajectory
    agent, joint = _fastest_joint(cell, traj)
    traj.t = traj.t / 2.04
    if rates == "removed":
        traj.qd = traj.qdd = None
    verdict = validate_plan(cell, spec, _step_with(plan, 0, traj))
    assert not verdict.valid
    reason = verdict.reasons[0].reason
    assert verdict.reasons[0].step == 1 and reason.kind == "limits"
    assert reason.message.startswith(f"Velocity limit failed: {agent}'s {joint} moves ")


def test_stated_velocities_that_do_not_match_the_positions_are_refused(cell_of, pack_plan) -> None:
    spec, plan = pack_plan
    traj = Plan.from_dict(plan.to_dict()).steps[0].trajectory
    traj.qd = traj.qd * 0.5
    verdict = validate_plan(cell_of("pack_grocery"), spec, _step_with(plan, 0, traj))
    assert not verdict.valid
    reason = verdict.reasons[0].reason
    assert reason.message.startswith(f"Velocities do not match positions: {reason.agent}'s ")


def test_an_expert_step_without_its_velocities_still_passes(cell_of, pack_plan) -> None:
    """Rates derived from positions and times hold a plan the timing made to its limits, stated or not."""
    spec, plan = pack_plan
    bare = Plan.from_dict(plan.to_dict())
    for step in bare.steps:
        step.trajectory.qd = step.trajectory.qdd = None
    verdict = validate_plan(cell_of("pack_grocery"), spec, bare)
    assert verdict.ok, verdict.summary()


@pytest.mark.parametrize("family", ["pack_grocery", "sort_cubes"])
def test_a_valid_plan_that_stops_short_names_each_object_and_the_rule(cell_of, family: str) -> None:
    cell = cell_of(family)
    spec = cell.family.sample(1)
    outcome = cell.run_expert(spec, 1)
    assert outcome.success, outcome.reason
    verdict = validate_plan(cell, spec, Plan([]))  # nothing done: valid, and every object where it started
    assert verdict.valid and not verdict.success
    objects = set(cell.family.sample(1).objects)
    named = {o for line in verdict.unmet for o in objects if line.startswith(o)}
    assert verdict.unmet and named and len(named) == len(verdict.unmet)  # a line per object still wrong
    rule = {"pack_grocery": "packed: in the bin", "sort_cubes": "each cube ends on its own panel"}[family]
    assert all(rule in line for line in verdict.unmet) and rule in verdict.summary()
    assert validate_plan(cell, spec, outcome.plan).unmet == []
