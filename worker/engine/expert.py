"""The family's expert as the planning module: a hand-written planner in place of the LLM (the paper's discussion:
MeCo "can potentially extend to ... manually designed" planners). It asks no LLM, so a cache it fills costs
physics only: how a benchmark builds a cache at the paper's k, as an earlier deployment would have built it."""

from __future__ import annotations

from collections.abc import Sequence

from sim.plan import Step
from sim.runner import Cell
from sim.seeds import EXPERT, Seeds
from worker.llm.loop import LoopResult, Usage


class ExpertPlanner:
    """Where a task names its planner "expert": planning goes to plan_with_expert, not to an LLM."""

    name = "expert"


def plan_with_expert(cell: Cell, seed: int, executed: Sequence[Step] = (), max_steps: int | None = None) -> LoopResult:
    """The expert's steps from the twin's current state, closed loop, until the task succeeds, the expert has no
    step, a step fails or `max_steps` (rounds, `executed` counted) are used. Step k plans with the generators of
    Seeds(seed, EXPERT, k), as Cell.run_expert's, so a task it plans from the start gets the expert's plan."""
    family = cell.family
    result = LoopResult([], Usage(), 0.0, 0.0, len(executed), False)
    while result.rounds < (max_steps or family.max_steps) and not family.success(cell.twin.state()):
        step = family.expert_step(cell.twin.state())
        if step is None:
            result.last_reasons, result.last_kinds = ["the expert has no step from this state"], ["expert"]
            break
        outcome = cell.run_step(step, Seeds(seed, EXPERT, result.rounds))
        result.rounds += 1
        result.motion_time_s += outcome.plan.ik_s + outcome.plan.motion_s
        result.sim_time_s += outcome.sim_s
        result.check_time_s += outcome.check_s
        if not outcome.ok:
            result.last_reasons = [r.text() for r in outcome.reasons]
            result.last_kinds = [r.kind for r in outcome.reasons]
            break
        result.steps.append(outcome.step)
    result.success = family.success(cell.twin.state())
    return result
