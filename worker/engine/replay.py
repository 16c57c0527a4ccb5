"""MeCo without the S-Planner as the paper has it (section 5.3): the reference's plan replayed as it is on the
new scene, trajectories and all, each step through the validator's checks and physics like any served plan.
Where a step fails the twin is put back to before it, so that continuous planning goes on from there."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from sim.plan import Step
from sim.runner import Cell
from sim.validate import check_step
from sim.validation import Reason
from worker.engine.task_model import CachedTask


@dataclass
class ReplayRun:
    steps: list[Step] = field(default_factory=list)  # the reference's steps that ran, as they were
    failed_at: int | None = None  # index of the reference step that failed
    reasons: list[Reason] = field(default_factory=list)
    sim_s: float = 0.0  # physics wall time [s]
    check_s: float = 0.0  # the validator's checks before physics [s]

    @property
    def failure(self) -> str | None:
        return None if self.failed_at is None else "\n".join(r.text() for r in self.reasons)


def replay(cell: Cell, reference: CachedTask) -> ReplayRun:
    """Run the reference's steps from the twin's state until one fails (the paper reports that such reuse
    almost never succeeds: the objects are elsewhere)."""
    run = ReplayRun()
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
    return run
