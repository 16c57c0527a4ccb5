"""Runs reproduce (DESIGN): a motion plan follows from its generator alone, not from what was planned before it
in the process; planners stop on an iteration count, the clock being only a safety net that reports a timeout;
`meco sim check` gives every seed the same plan on every run."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim import motion
from sim.motion import DENSE_STEP, MotionStatus, first_collision, plan_motion
from sim.runner import Cell

MECO = shutil.which("meco") or str(Path(sys.executable).with_name("meco"))


def _blocked_pair(cell: Cell) -> tuple[np.ndarray, np.ndarray]:
    """Two free configurations whose straight line collides, so that OMPL has to plan between them."""
    ch, twin = cell.checker, cell.twin
    allowed = ch.allowed({}, {})
    rng = np.random.default_rng(5)
    while True:
        a, b = (np.clip(twin.home + rng.uniform(-1.2, 1.2, len(twin.home)), twin.lo, twin.hi) for _ in range(2))
        if (ch.is_free(a, allowed) and ch.is_free(b, allowed)
                and first_collision(ch, np.array([a, b]), allowed, ch.margin, None, DENSE_STEP) is not None
                and plan_motion(ch, a, [b], allowed, rng=np.random.default_rng(0))):
            return a, b


@pytest.fixture
def blocked(cell_of):  # noqa: ANN001, ANN201
    """Sort's checker on the scene of seed 0, its allowed contacts, and a pair OMPL has to plan between."""
    cell = cell_of("sort_cubes")
    cell.reset(cell.family.sample(0))
    ch = cell.checker
    ch.sync()
    return (ch, ch.allowed({}, {}), *_blocked_pair(cell))


def test_plan_motion_with_the_same_seed_gives_the_same_path_after_other_planning(blocked) -> None:
    ch, allowed, a, b = blocked
    first = plan_motion(ch, a, [b], allowed, rng=np.random.default_rng(7))
    for seed in (8, 9):  # other solves in between draw from OMPL's generators
        plan_motion(ch, b, [a], allowed, rng=np.random.default_rng(seed))
    again = plan_motion(ch, a, [b], allowed, rng=np.random.default_rng(7))
    assert first and first.iterations > 0
    np.testing.assert_array_equal(again.path, first.path)
    assert again.iterations == first.iterations
    other = plan_motion(ch, a, [b], allowed, rng=np.random.default_rng(8))
    assert other and not np.array_equal(other.path, first.path)  # the seed decides, not a hidden state


def test_the_iteration_count_decides_where_a_solve_stops(blocked, monkeypatch: pytest.MonkeyPatch) -> None:
    ch, allowed, a, b = blocked
    solved = plan_motion(ch, a, [b], allowed, rng=np.random.default_rng(7), attempts=1)
    assert solved and solved.iterations >= 1
    monkeypatch.setattr(motion, "ITERATIONS", solved.iterations)
    again = plan_motion(ch, a, [b], allowed, rng=np.random.default_rng(7), attempts=1)
    np.testing.assert_array_equal(again.path, solved.path)
    monkeypatch.setattr(motion, "ITERATIONS", solved.iterations - 1)  # one short of what this seed needs
    short = plan_motion(ch, a, [b], allowed, rng=np.random.default_rng(7), attempts=1)
    assert short.status is MotionStatus.NO_PATH and short.iterations == solved.iterations - 1
    late = plan_motion(ch, a, [b], allowed, budget_s=0.0, rng=np.random.default_rng(7))
    assert late.status is MotionStatus.TIMEOUT  # the safety net ends the call, no attempt follows


def test_the_expert_gets_the_same_plan_after_other_tasks_in_the_process(cell_of) -> None:
    cell = cell_of("pack_grocery")  # seed 0 needs OMPL between its steps' via-points
    spec = cell.family.sample(0)
    first = cell.run_expert(spec, 0)
    cell.run_expert(cell.family.sample(3), 3)  # other planning and physics in between
    again = cell.run_expert(spec, 0)
    assert first.success and again.success
    assert json.dumps(again.plan.to_dict(), sort_keys=True) == json.dumps(first.plan.to_dict(), sort_keys=True)


def _check(family: str, seeds: str) -> dict:
    run = subprocess.run([MECO, "sim", "check", "--family", family, "--seeds", seeds, "--json"],
                         capture_output=True, text=True, timeout=900, check=False)
    assert run.returncode == 0, run.stderr[-3000:]
    return {r["seed"]: (r["success"], r["steps"], r["plan"]) for r in json.loads(run.stdout)["results"]}


def test_sim_check_gives_each_seed_the_same_plan_on_every_run() -> None:
    first, second = _check("pack_grocery", "0-1"), _check("pack_grocery", "0-1")
    assert sorted(first) == [0, 1] and all(ok for ok, _, _ in first.values())
    assert second == first
