"""MeCo without the S-Planner as the paper has it (section 5.3): the reference's plan replayed as it is on the
new scene, trajectories and all, each step through the validator's checks and physics like any served plan.
Where a step fails the twin is put back to before it, so that continuous planning goes on from there."""

from __future__ import annotations

import time

from sim.runner import Cell
from sim.validate import check_step
from worker.engine.splanner import SPlannerRun
from worker.engine.task_model import CachedTask


def replay_plan(cell: Cell, reference: CachedTask) -> SPlannerRun:
    """Run the reference's steps from the twin's state until one fails (the paper reports that such reuse
    almost never succeeds: the objects are elsewhere). The run reads as an S-Planner's that reused every phase
    as it was and planned none."""
    run = SPlannerRun()
    t_start = time.perf_counter()
    for i, step in enumerate(reference.plan.steps):
        before = cell.twin.snapshot()
        t0 = time.perf_counter()
        reasons, trace = check_step(cell, step)
        physics = trace.wall_s if trace is not None else 0.0
        run.sim_s += physics
        run.check_s += time.perf_counter() - t0 - physics
        if reasons:
            cell.twin.restore(before)
            run.failed_at, run.reasons = i, reasons
            break
        run.steps.append(step)
    run.time_s = time.perf_counter() - t_start
    return run
