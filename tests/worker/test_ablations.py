"""The paper's ablations as engine switches (worker/engine/ablations.py): each leaves exactly its mechanism out."""

from __future__ import annotations

import pytest

from sim.families import load
from sim.plan import Plan
from tests.worker.rig import Rig
from tests.worker.test_engine import Recording, _expert_reference, _nudged, broken_at_step_two
from worker.engine.caching import admit_every
from worker.engine.engine import Engine
from worker.engine.similarity import point_mapping
from worker.engine.store import InMemoryStore
from worker.engine.task_model import CachedTask
from worker.llm.client import ChatClient
from worker.llm.prompts import EXAMPLE_HEADING

SORT = load("sort_cubes")


@pytest.fixture
def engine(standin, cells):
    eng = Engine(Recording(ChatClient(standin, "meco-standin")), "central")
    eng.cells = cells
    return Rig(eng, InMemoryStore())


def _cache(engine: Rig, *tasks: CachedTask) -> None:
    for t in tasks:
        engine.store.add(t)
    engine.store.set_cache_ids(tasks[0].family, [t.id for t in tasks])


def test_without_similarity_testing_the_nearest_cached_task_is_the_reference_untested(engine) -> None:
    family = engine.cell("sort_cubes").family
    ref = _expert_reference(engine, "sort_cubes", 0)
    _cache(engine, ref)
    other = family.sample(7)  # a scene Pi says is not similar to the reference
    assert not point_mapping(family, ref.spec, other).similar
    full = engine.solve(other, seed=7, admit_result=False)
    assert full.source == "llm" and full.reference_task is None
    ablated = engine.solve(other, seed=7, admit_result=False, ablation="no-similarity")
    assert ablated.reference_task == ref.id and ablated.source in ("s_planner", "s_planner+llm")
    assert "no similarity testing" in ablated.search["candidates"][0]["reason"]


def test_without_the_splanner_a_hit_goes_to_the_llm_with_the_reference_as_an_example(engine) -> None:
    ref = _expert_reference(engine, "sort_cubes", 1)
    _cache(engine, ref)
    engine.client.prompts.clear()
    ablated = engine.solve(_nudged(ref.spec), seed=1, admit_result=False, ablation="no-splanner")
    assert ablated.source == "llm" and ablated.reference_task == ref.id and ablated.metrics.llm_calls > 0
    assert EXAMPLE_HEADING.split("\n")[0] in engine.client.prompts[0]
    assert ref.plan.steps[0].lines()[0] in engine.client.prompts[0]
    assert engine.solve(ref.spec, seed=1, admit_result=False, ablation="no-splanner").source == "llm", \
        "an identical task too goes to the LLM"
    full = engine.solve(_nudged(ref.spec), seed=1, admit_result=False)
    assert full.source == "s_planner" and full.metrics.llm_calls == 0


def test_without_continuous_planning_the_llm_starts_over_from_the_initial_scene(engine) -> None:
    ref = _expert_reference(engine, "sort_cubes", 1)
    steps = ref.plan.steps
    _cache(engine, broken_at_step_two(ref))
    engine.client.prompts.clear()
    ablated = engine.solve(_nudged(ref.spec), seed=1, admit_result=False, ablation="no-continuous")
    assert ablated.source == "llm" and ablated.reference_task == "broken2"
    first = engine.client.prompts[0]  # a fresh round: no executed step in its history, no feedback
    assert "== Round#1 ==" not in first and "[Environment Feedback]:\n" not in first
    assert ablated.success
    # The plan is the LLM's from the start: its first step was planned anew, not the S-Planner's executed one.
    assert ablated.plan.steps[0].trajectory is not steps[0].trajectory
    engine.client.prompts.clear()
    full = engine.solve(_nudged(ref.spec), seed=1, admit_result=False)
    assert full.source == "s_planner+llm" and "== Round#1 ==" in engine.client.prompts[0]
    assert "[Environment Feedback]:\n" in engine.client.prompts[0]


def test_without_selective_caching_every_success_is_admitted_and_the_oldest_leaves_first() -> None:
    store = InMemoryStore()
    made = []
    for i in range(4):  # S = 9 > any S_base, and all of one signature: admit would refuse every one after k
        task = CachedTask("sort_cubes", SORT.sample(i), Plan(), 9, "same", id=f"t{i}", created_at=float(i))
        made.append(task)
        assert admit_every(store, task, 2, True).admitted
    assert sorted(t.id for t in store.global_table("sort_cubes")) == ["t2", "t3"]
    assert not admit_every(store, made[0], 2, False).admitted

