"""One execution is the validation: the S-Planner runs each step through the validator's checks and physics as
it will be served, so the plan it serves, validated on its own from the initial scene, gets the same verdict
and ends in the same state."""

from __future__ import annotations

import numpy as np
import pytest

from sim.plan import Plan
from sim.runner import Cell
from sim.validate import validate_plan
from tests.worker.rig import expert_reference
from worker.engine.plans import as_served, unreadable
from worker.engine.scenarios import _perturb
from worker.engine.splanner import run_splanner


def _poses(cell: Cell) -> np.ndarray:
    state = cell.twin.state()
    return np.concatenate([np.concatenate([o.position, o.quat]) for _, o in sorted(state.objects.items())])


@pytest.mark.parametrize("family", ["sort_cubes", "pack_grocery"])
def test_the_splanners_run_and_the_validator_agree_on_verdict_and_final_poses(cells, family: str) -> None:
    ref = expert_reference(cells, family, 3)
    cell = cells[family]
    spec = _perturb(ref.spec, np.random.default_rng(3), 0.5)
    cell.reset(spec)
    run = run_splanner(cell, ref, 3)
    ran_ok = run.failed_at is None and cell.family.success(cell.twin.state())
    after_run = _poses(cell)
    plan = Plan(run.steps)
    assert unreadable(cell.family, plan) is None
    verdict = validate_plan(cell, spec, as_served(cell.family, plan))
    assert verdict.valid and verdict.success == ran_ok, verdict.summary()
    np.testing.assert_array_equal(_poses(cell), after_run)
