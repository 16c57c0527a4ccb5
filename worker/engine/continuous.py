"""Continuous planning (paper, section 3.4): when the S-Planner's adaptation breaks at step j, the LLM plans on
from the twin's state at step j, told which steps were done and why step j failed, instead of from scratch. The
planning module is the LLM's planner or the family's expert (worker/engine/expert.py), chosen here."""

from __future__ import annotations

from collections.abc import Sequence

from sim.plan import Step
from sim.runner import Cell
from worker.engine.expert import ExpertPlanner, plan_with_expert
from worker.llm.loop import LoopResult, plan_with_llm
from worker.llm.planner import Chat, Planner
from worker.llm.planners import PLANNERS

NOT_COMPLETE = "The reference plan has been carried out but the task is not complete; plan the remaining steps."


def planner_named(name: str) -> Planner | ExpertPlanner:
    """The planning module of a task's `planner` (an LLM planner's name, or "expert")."""
    return ExpertPlanner() if name == ExpertPlanner.name else PLANNERS[name]()


def plan_task(cell: Cell, planner: Planner | ExpertPlanner, client: Chat, seed: int, *,
              executed: Sequence[Step] = (), failure: str | None = None, example: str = "") -> LoopResult:
    """The rest of the task from the twin's current state by `planner` (worker.llm.loop.plan_with_llm's
    arguments; the expert reads neither the failure nor the example: it plans from the state)."""
    if isinstance(planner, ExpertPlanner):
        return plan_with_expert(cell, seed, executed, cell.family.max_steps)
    return plan_with_llm(cell, planner, client, seed, executed=executed, failure=failure,
                         max_steps=cell.family.max_steps, example=example)


def continue_plan(cell: Cell, planner: Planner | ExpertPlanner, client: Chat, seed: int, done: Sequence[Step],
                  failure: str | None) -> LoopResult:
    """The rest of the task from where the twin is: `done` are the steps executed so far (the LLM sees them in
    its history), `failure` the reasons the next one was refused (None: the reference ran out). `seed` is the
    task's: the LLM's rounds are numbered on from `done`, so each plans with generators of its own."""
    return plan_task(cell, planner, client, seed, executed=done, failure=failure or NOT_COMPLETE)
