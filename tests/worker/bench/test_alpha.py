"""`meco bench alpha`'s forced reuse: each attempted step of the reference gives its subtasks alpha_i and one
outcome; steps after the first failure are not counted."""

from __future__ import annotations

from tests.worker.rig import expert_reference
from worker.bench.alpha import FRESH_SEED, pair_records
from worker.engine.traces import TraceCache


def test_a_forced_reuse_records_every_attempted_subtask_once(cells, cell_of) -> None:  # noqa: ANN001
    ref = expert_reference(cells, "pack_grocery", 0)
    cell = cell_of("pack_grocery")
    got = pair_records(cell, ref, FRESH_SEED, TraceCache())
    assert got is not None
    records, task = got
    assert task["steps"] == len(ref.plan.steps) and 0 <= task["steps_done"] <= task["steps"]
    assert 0.0 <= task["alpha"] <= 1.0
    assert records and all(0.0 <= r["alpha"] <= 1.0 and r["verb"] in ("PICK", "PLACE") for r in records)
    failed = {r["step"] for r in records if not r["ok"]}
    assert len(failed) <= 1
    assert all(r["step"] <= task["steps_done"] for r in records)
    assert all(r["ok"] == (r["step"] < task["steps_done"]) for r in records)
    if task["success"]:
        assert not failed
    cell.reset(cell.family.sample(FRESH_SEED))
    state = cell.twin.state()
    for j in {r["step"] for r in records}:
        assert sum(r["step"] == j for r in records) == len(cell.family.subtasks(ref.plan.steps[j], state))
