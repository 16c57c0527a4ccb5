"""The paper's ablations as engine switches (worker/engine/ablations.py): each leaves exactly its mechanism out."""

from __future__ import annotations

import pytest

from sim.families import load
from sim.plan import Plan
from tests.worker.engine.test_engine import Recording, _expert_reference, _nudged, broken_at_step_two
from tests.worker.rig import Rig
from worker.engine.caching import admit, admit_fifo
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


def test_without_the_splanner_the_reference_plan_is_replayed_as_it_is_and_the_llm_continues_where_it_breaks(
        engine) -> None:
    ref = _expert_reference(engine, "sort_cubes", 4)
    _cache(engine, ref)
    same = engine.solve(ref.spec, seed=1, admit_result=False, ablation="no-splanner")  # no identical shortcut
    assert (same.source, same.reference_task, same.success, same.metrics.llm_calls) == ("replay", ref.id, True, 0)
    assert [s.trajectory for s in same.plan.steps] == [s.trajectory for s in ref.plan.steps]
    assert same.metrics.sim_time_s > 0 and same.metrics.reused_phases == 0  # run, not adapted
    engine.store = InMemoryStore()
    engine.engine.keyed.clear()  # a new store: its keyless entries get their keys again
    _cache(engine, broken_at_step_two(ref))
    engine.client.prompts.clear()
    broken = engine.solve(ref.spec, seed=1, admit_result=False, ablation="no-splanner")
    assert (broken.source, broken.reference_task) == ("replay+llm", "broken2") and broken.success
    assert broken.plan.steps[0].trajectory is ref.plan.steps[0].trajectory  # the reference's first step, as it was
    assert "== Round#1 ==" in engine.client.prompts[0] and "[Environment Feedback]:\n" in engine.client.prompts[0]


def test_our_variant_without_the_splanner_sends_a_hit_to_the_llm_with_the_reference_as_an_example(engine) -> None:
    ref = _expert_reference(engine, "sort_cubes", 4)
    _cache(engine, ref)
    engine.client.prompts.clear()
    ablated = engine.solve(_nudged(ref.spec), seed=1, admit_result=False, ablation="no-splanner-example")
    assert ablated.source == "llm" and ablated.reference_task == ref.id and ablated.metrics.llm_calls > 0
    assert EXAMPLE_HEADING.split("\n")[0] in engine.client.prompts[0]
    assert ref.plan.steps[0].lines()[0] in engine.client.prompts[0]
    assert engine.solve(ref.spec, seed=1, admit_result=False, ablation="no-splanner-example").source == "llm", \
        "an identical task too goes to the LLM"
    full = engine.solve(_nudged(ref.spec), seed=1, admit_result=False)
    assert full.source == "s_planner" and full.metrics.llm_calls == 0


def test_without_continuous_planning_the_llm_starts_over_from_the_initial_scene(engine) -> None:
    ref = _expert_reference(engine, "sort_cubes", 4)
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


def _same_four() -> list[CachedTask]:
    """S = 9 > any S_base, and all of one signature: selective caching would refuse every one after k."""
    return [CachedTask("sort_cubes", SORT.sample(i), Plan(), 9, "same", id=f"t{i}", created_at=float(i))
            for i in range(4)]


def test_without_selective_caching_every_success_is_stored_and_the_cache_table_fills_with_copies() -> None:
    store, made = InMemoryStore(), _same_four()
    assert not admit(store, made[0], SORT.s_base(made[0].spec), 2, True).admitted  # with it: S > S_base
    for task in made:
        assert admit(store, task, None, 2, True).admitted
    assert sorted(t.id for t in store.global_table("sort_cubes")) == ["t0", "t1", "t2", "t3"]  # nothing evicted
    table = store.cache_table("sort_cubes")
    assert {t.signature for t in table} == {"same"} and len(table) == 2
    assert not admit(store, made[0], None, 2, False).admitted


def test_our_fifo_variant_without_selective_caching_admits_every_success_and_the_oldest_leaves_first() -> None:
    store, made = InMemoryStore(), _same_four()
    for task in made:
        assert admit_fifo(store, task, 2, True).admitted
    assert sorted(t.id for t in store.global_table("sort_cubes")) == ["t2", "t3"]
    assert not admit_fifo(store, made[0], 2, False).admitted

