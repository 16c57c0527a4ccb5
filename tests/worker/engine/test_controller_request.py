"""A request shaped for a controller, in the engine: a start state the plan starts at (new and from the cache), a
start state in collision refused, speed scaling applied by the timing, a deadline that stops planning where it is,
and a code on every failure."""

from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
import pytest

from sim.errors import ErrorCode, TimedOut
from sim.plan import Plan
from sim.task import TaskSpec
from tests.worker.rig import Rig, Unhelpful
from worker.engine.engine import Engine
from worker.engine.store import InMemoryStore

# Every robot turned 0.3 rad at its first arm joint (its rail stays): clear of everything in both families.
TURN = 0.3


def _away(rig: Rig, family: str) -> dict[str, tuple[float, ...]]:
    twin = rig.cell(family).twin
    out = {}
    for robot, sl in twin.slices.items():
        q = twin.home[sl].copy()
        q[1] += TURN
        out[robot] = tuple(q)
    return out


def _first_q(plan: Plan) -> np.ndarray:
    return next(s.trajectory.q[0] for s in plan.steps if s.trajectory is not None)


def _duration(plan: Plan) -> float:
    return sum(float(s.trajectory.t[-1]) for s in plan.steps if s.trajectory is not None)


@pytest.mark.parametrize("family", ["sort_cubes", "pack_grocery"])
def test_a_plan_starts_at_the_given_start_state_new_and_from_the_cache(rig, family) -> None:
    spec = rig.cell(family).family.sample(3)
    start = _away(rig, family)
    q0 = np.concatenate([start[r] for r in rig.cell(family).twin.slices])
    new = rig.solve(replace(spec, start=start), seed=3)
    assert (new.success, new.source, new.code) == (True, "llm", None), new.error
    assert np.allclose(_first_q(new.plan), q0, atol=1e-5)  # as stated (to the micro-radian)
    again = rig.solve(replace(spec, start=start), seed=3)  # identical to the first: served as it is
    assert (again.source, again.success) == ("identical", True)
    moved = dict(start)
    robot = next(iter(moved))
    moved[robot] = (moved[robot][0], moved[robot][1] + 0.1, *moved[robot][2:])
    reused = rig.solve(replace(spec, start=moved), seed=3)  # a start the cache never saw: its first motion re-planned
    assert reused.success and reused.source == "s_planner" and reused.metrics.llm_calls == 0
    assert np.allclose(_first_q(reused.plan), np.concatenate([moved[r] for r in rig.cell(family).twin.slices]),
                       atol=1e-5)


def test_a_start_state_in_collision_is_refused_with_its_code(rig) -> None:
    family = "pack_grocery"
    twin = rig.cell(family).twin
    sl = twin.slices["Alice"]
    q = twin.home[sl].copy()
    q[2] += 2.5  # the shoulder swung down through the table
    solution = rig.solve(replace(rig.cell(family).family.sample(3), start={"Alice": tuple(q)}), seed=3)
    assert (solution.success, solution.code) == (False, ErrorCode.START_STATE_IN_COLLISION)
    assert "Alice-table" in solution.error and solution.metrics.llm_calls == 0


def test_half_speed_takes_about_twice_as_long_within_half_the_limits(rig) -> None:
    family = "sort_cubes"
    spec = rig.cell(family).family.sample(3)
    full = rig.solve(spec, seed=3)
    half = rig.solve(replace(spec, scaling=(0.5, 0.5)), seed=3)
    assert full.success and half.success and half.source == "s_planner"  # not the full-speed plan as it is
    ratio = _duration(half.plan) / _duration(full.plan)
    # Velocity-bound motion takes 2x, acceleration-bound 1/sqrt(0.5) = 1.41x; the reused paths are the same.
    assert math.sqrt(2) - 0.05 <= ratio <= 2.05, ratio
    assert ratio >= 1.5, ratio  # partly velocity-bound (measured 1.59 here; 1.87 on RoCoBench's seed 3)
    twin = rig.cell(family).twin
    for step in half.plan.steps:
        if step.trajectory is not None and step.trajectory.qd is not None:
            assert np.all(np.abs(step.trajectory.qd) <= 0.5 * twin.vmax + 1e-9)
            assert np.all(np.abs(step.trajectory.qdd) <= 0.5 * twin.amax + 1e-9)


def test_past_its_deadline_planning_stops_where_it_is(rig) -> None:
    family = "pack_grocery"
    rig.cell(family)  # loaded before the clock starts, as a worker keeps it
    t0 = time.time()
    with pytest.raises(TimedOut):
        rig.solve(rig.cell(family).family.sample(5), seed=5, deadline=t0 + 0.5)
    assert time.time() - t0 < 1.5
    assert rig.cell(family).twin.deadline is None  # the next task on this cell has its own
    assert rig.store.global_table(family) == []


def test_every_failure_has_a_code(cells) -> None:
    rig = Rig(Engine(Unhelpful(), "central", llm_budget_s=5.0), InMemoryStore())
    rig.engine.cells = cells
    family = rig.cell("sort_cubes").family
    unplanned = rig.solve(family.sample(1), seed=1)
    assert (unplanned.success, unplanned.code) == (False, ErrorCode.PLANNING_FAILED)
    spec = family.sample(1)
    first, second = list(spec.objects)[:2]
    stacked = TaskSpec(spec.family, {**spec.objects, second: spec.objects[first]})  # two cubes in one place
    refused = rig.solve(stacked, seed=1)
    assert (refused.success, refused.code) == (False, ErrorCode.INVALID_REQUEST)
    assert "interpenetrate" in refused.error
