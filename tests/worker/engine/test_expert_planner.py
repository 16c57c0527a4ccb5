"""The family's expert as a task's planner ("expert"): the expert's own plan, no LLM asked, offered to the cache
like any plan; and continued from a step, the rest of the expert's plan."""

from __future__ import annotations

from sim.families import load
from sim.runner import Cell
from sim.seeds import EXPERT, Seeds
from tests.worker.rig import Unhelpful
from worker.engine.engine import Engine
from worker.engine.expert import plan_with_expert
from worker.engine.store import InMemoryStore


class Counting(Unhelpful):
    calls = 0

    def chat(self, messages, max_tokens, temperature=0.0):  # noqa: ANN001, ANN201
        self.calls += 1
        return super().chat(messages, max_tokens, temperature)


def _dicts(steps) -> list[dict]:  # noqa: ANN001
    return [s.to_dict() for s in steps]


def test_a_task_planned_by_the_expert_is_the_experts_plan_and_asks_no_llm(cells) -> None:  # noqa: ANN001
    cell = cells.setdefault("sort_cubes", Cell(load("sort_cubes")))
    spec = cell.family.sample(10_001)
    expert = cell.run_expert(spec, 3)
    llm = Counting()
    engine = Engine(llm, "central")
    engine.cells = cells
    store = InMemoryStore()
    sol = engine.solve(store, spec, memoize=True, search_cache=False, planner="expert", seed=3)
    assert expert.success and sol.success and llm.calls == 0
    assert (sol.metrics.llm_calls, sol.metrics.prompt_tokens) == (0, 0)
    assert _dicts(sol.plan.steps) == _dicts(expert.plan.steps) and len(expert.plan.steps) > 1
    assert sol.admission.admitted and len(store.global_table("sort_cubes")) == 1
    # from its first step on: the rest of the expert's plan, each step with the expert's own generators
    cell.reset(spec)
    first = cell.run_step(cell.family.expert_step(cell.twin.state()), Seeds(3, EXPERT, 0))
    assert first.ok
    rest = plan_with_expert(cell, 3, executed=[first.step])
    assert rest.success and rest.usage.calls == 0
    assert _dicts([first.step, *rest.steps]) == _dicts(expert.plan.steps)
