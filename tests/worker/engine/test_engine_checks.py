"""What the engine lets out: every plan it serves or caches passes the validator from the initial scene, a
scene is settled (or refused) before planning, and the source says how the plan came about."""

from __future__ import annotations

import dataclasses
import time

import pytest

import worker.engine.engine
from sim.reasons import Reason
from sim.task import ObjectPose, TaskSpec
from sim.validate import StepReason, validate_plan
from tests.worker.rig import Rig, Unhelpful
from worker.engine.engine import Engine, Solution
from worker.engine.store import InMemoryStore
from worker.engine.task_model import CachedTask, signature
from worker.llm.client import ChatReply, LLMError


def _reference(rig: Rig, family: str, seed: int) -> CachedTask:
    cell = rig.cell(family)
    spec = cell.family.sample(seed)
    outcome = cell.run_expert(spec, seed)
    assert outcome.success, outcome.reason
    task = CachedTask(family, spec, outcome.plan, len(outcome.plan.steps), signature(cell.family, spec))
    rig.store.add(task)
    rig.store.refresh(family, 50)
    return task


def _with(spec: TaskSpec, name: str, position: tuple[float, float, float]) -> TaskSpec:
    return dataclasses.replace(spec, objects={**spec.objects, name: ObjectPose(position, spec.objects[name].yaw)})


def _assert_passes(rig: Rig, spec: TaskSpec, solution: Solution) -> None:
    verdict = validate_plan(rig.cell(spec.family), spec, solution.plan)
    assert verdict.ok, verdict.summary()


def test_a_similar_task_is_adapted_by_the_s_planner_and_counts_its_phases(rig) -> None:
    ref = _reference(rig, "sort_cubes", 3)
    x, y, z = ref.spec.objects["blue_square"].position
    spec = _with(ref.spec, "blue_square", (x + 0.01, y - 0.01, z))
    solution = rig.solve(spec, seed=2)
    assert solution.success and solution.source == "s_planner" and solution.reference_task == ref.id
    m = solution.metrics
    assert m.llm_calls == 0 and m.reused_phases + m.replanned_phases >= len(solution.plan.steps)
    assert m.validation_time_s > 0 and m.sim_time_s >= m.validation_time_s
    _assert_passes(rig, spec, solution)
    again = rig.solve(TaskSpec.from_dict(ref.spec.to_dict()), seed=2)
    assert again.source == "identical" and again.metrics.sim_time_s == 0


def test_an_item_where_the_reference_carries_another_is_not_shoved(rig) -> None:
    """The issue's case: in a Pack scene where an item stands where the cached plan's carried item passes, the
    served plan (adapted, or the LLM's when alpha falls below tau) never pushes it: it passes the validator."""
    ref = _reference(rig, "pack_grocery", 0)
    bx, by, _ = ref.spec.objects["bread"].position
    spec = _with(ref.spec, "banana", (bx, by + 0.09, ref.spec.objects["banana"].position[2]))
    assert not validate_plan(rig.cell("pack_grocery"), spec, ref.plan).valid  # the reference as it is would
    solution = rig.solve(spec, seed=0)
    if solution.success:
        _assert_passes(rig, spec, solution)
    else:
        assert solution.admission is None or not solution.admission.admitted


def test_a_floating_object_is_planned_where_it_settles(rig) -> None:
    spec = rig.cell("sort_cubes").family.sample(3)
    x, y, z = spec.objects["pink_polygon"].position
    floating = _with(spec, "pink_polygon", (x, y, z + 0.12))
    solution = rig.solve(floating, seed=3)
    assert solution.settled.keys() == {"pink_polygon"} and solution.settled["pink_polygon"] > 0.1
    assert solution.success, solution.error
    _assert_passes(rig, floating, solution)


def test_interpenetrating_objects_are_refused_before_any_llm_call(rig) -> None:
    spec = rig.cell("sort_cubes").family.sample(3)
    x, y, z = spec.objects["blue_square"].position
    solution = rig.solve(_with(spec, "yellow_trapezoid", (x + 0.02, y, z)), seed=3)
    assert not solution.success and solution.source is None
    assert "blue_square and yellow_trapezoid" in solution.error and "interpenetrate" in solution.error
    assert solution.metrics.llm_calls == 0 and solution.admission is None
    assert rig.store.global_table("sort_cubes") == []


def test_a_plan_that_does_not_read_back_as_served_is_neither_served_nor_cached(rig, monkeypatch) -> None:
    fault = StepReason(2, Reason("parse", "Alice's PATH is missing or badly formatted", "Alice", "Actions"))
    monkeypatch.setattr(worker.engine.engine, "unreadable", lambda family, plan: fault)
    solution = rig.solve(rig.cell("sort_cubes").family.sample(4), seed=4)
    assert not solution.success and not solution.admission.admitted
    assert solution.error == ("the plan does not read back as served: step 2: Alice's PATH is missing or badly "
                              "formatted")
    assert rig.store.global_table("sort_cubes") == []


class _Slow:
    """An LLM that takes 0.3 s per call and never gives a plan."""

    def __init__(self) -> None:
        self.calls = 0

    def chat(self, messages, max_tokens, temperature=0.0) -> ChatReply:  # noqa: ANN001
        self.calls += 1
        time.sleep(0.3)
        return ChatReply("I am still thinking.", 10, 5, 0.3)


def test_a_task_stops_asking_the_llm_once_its_budget_is_spent(cells) -> None:  # noqa: ANN001
    slow = _Slow()
    engine = Engine(slow, "central", llm_budget_s=1.0)
    engine.cells = cells
    with pytest.raises(LLMError, match="LLM time budget of 1 s is used up"):
        engine.solve(InMemoryStore(), engine.cell("sort_cubes").family.sample(4), seed=4)
    assert 3 <= slow.calls <= 5


@pytest.mark.parametrize("family", ["pack_grocery", "sort_cubes"])
def test_a_failed_task_says_which_object_breaks_which_rule_and_why_the_llm_failed(cells, family: str) -> None:  # noqa: ANN001
    engine = Engine(Unhelpful(), "central")
    engine.cells = cells
    spec = engine.cell(family).family.sample(4)
    solution = engine.solve(InMemoryStore(), spec, seed=4)
    assert not solution.success and solution.error.startswith("the task is not complete after the last step (0 ")
    rule = {"pack_grocery": "packed: in the bin", "sort_cubes": "each cube ends on its own panel"}[family]
    assert rule in solution.error and any(f"{o} is " in solution.error for o in spec.objects)
    assert "was refused: " in solution.error  # the planner's last attempt, and why
