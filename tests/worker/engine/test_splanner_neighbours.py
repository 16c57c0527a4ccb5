"""A carried object may leave an object it rested against when it was grasped: Pack's similar task of seed 5
has the bread touching the milk when Bob grasps it, and every later motion used to be refused at its start."""

from __future__ import annotations

from sim.execution import execute
from sim.families import load
from sim.plan import Plan
from sim.runner import Cell
from sim.validate import validate_plan
from worker.engine.scenarios import similar_to_expert
from worker.engine.splanner import run_splanner


def test_the_splanner_lifts_an_item_off_the_one_it_leans_on() -> None:
    cell, seed = Cell(load("pack_grocery")), 5
    ref, similar = similar_to_expert(cell, seed)
    cell.reset(similar)
    run = run_splanner(cell, ref, seed)
    assert run.failed_at is None, run.reasons
    assert validate_plan(cell, similar, Plan(run.steps)).ok
    cell.reset(similar)  # the bread leans on the milk when it is grasped
    assert not execute(cell.twin, run.steps[0].trajectory).faults
    cell.checker.sync()
    assert cell.checker.held["Bob"].obj == "bread" and "milk" in cell.checker.held["Bob"].against
