"""An engine and the store it solves against, as one object for the engine tests; a family's expert solution
as the cached reference the reuse tests start from."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sim.families import load
from sim.runner import Cell
from sim.task import TaskSpec
from worker.engine.engine import Engine, Solution
from worker.engine.store import InMemoryStore
from worker.engine.task_model import CachedTask
from worker.llm.client import ChatReply


class Unhelpful:
    """An LLM whose every answer is unreadable: a failure injected where the LLM would have to save the task."""

    def chat(self, messages, max_tokens, temperature=0.0):  # noqa: ANN001, ANN201
        return ChatReply("I would rather not.", 10, 5, 0.0)


@dataclass
class Rig:
    engine: Engine
    store: InMemoryStore

    @property
    def client(self) -> Any:
        return self.engine.client

    def cell(self, family: str) -> Cell:
        return self.engine.cell(family)

    def solve(self, spec: TaskSpec, **options: Any) -> Solution:
        return self.engine.solve(self.store, spec, **options)


def expert_reference(cells: dict[str, Cell], family: str, seed: int) -> CachedTask:
    """The expert's plan of the family's scene `seed`, solved in physics, as a cached task with its keys."""
    cell = cells.setdefault(family, Cell(load(family)))
    spec = cell.family.sample(seed)
    outcome = cell.run_expert(spec, seed)
    assert outcome.success, outcome.reason
    return CachedTask.solved(cell.family, spec, outcome.plan)
