"""Selective caching: LFU top-k with ties and with k reached, the admission rule, de-duplication."""

from __future__ import annotations

from sim.plan import Plan
from sim.task import ObjectPose, TaskSpec
from worker.engine.caching import admit, record_hit
from worker.engine.store import InMemoryStore, top_k
from worker.engine.task_model import CachedTask


def _task(name: str, steps: int = 4, sig: str | None = None) -> CachedTask:
    spec = TaskSpec("sort_cubes", {"blue_square": ObjectPose((0.0, 0.5, 0.2))})
    return CachedTask("sort_cubes", spec, Plan(), steps, sig or name, id=name)


def test_top_k_takes_the_most_frequent_and_breaks_ties_by_recency() -> None:
    a, b, c, d = (_task(n) for n in "abcd")  # created in this order
    a.frequency, b.frequency, c.frequency, d.frequency = 3, 1, 1, 0
    assert top_k([a, b, c, d], 2) == ["a", "c"]  # b and c tie at 1: c is newer
    b.touch()  # b used most recently now
    assert top_k([a, b, c, d], 2) == ["a", "b"]
    assert top_k([a, b, c, d], 10) == ["a", "b", "c", "d"]


def test_cache_table_stays_at_k_and_a_hit_can_promote_a_task() -> None:
    store = InMemoryStore()
    tasks = [_task(f"t{i}") for i in range(4)]
    for t in tasks:
        assert admit(store, t, s_base=5, k=3, success=True).admitted
    assert len(store.cache_ids("sort_cubes")) == 3
    assert len(store.global_table("sort_cubes")) == 4
    assert "t0" not in store.cache_ids("sort_cubes")  # all at f = 0: the oldest drops out
    assert record_hit(store, tasks[0], k=3) == 1
    assert store.cache_ids("sort_cubes")[0] == "t0"
    assert len(store.cache_ids("sort_cubes")) == 3


def test_admission_needs_success_and_few_enough_steps() -> None:
    store = InMemoryStore()
    assert not admit(store, _task("slow", steps=7), s_base=6, k=5, success=True).admitted
    assert not admit(store, _task("failed", steps=3), s_base=6, k=5, success=False).admitted
    verdict = admit(store, _task("ok", steps=6), s_base=6, k=5, success=True)
    assert verdict.admitted and store.get("ok") is not None
    assert "S=7 > S_base=6" in admit(store, _task("slow2", steps=7), s_base=6, k=5, success=True).reason


def test_same_signature_is_deduplicated_only_once_the_table_is_full() -> None:
    store = InMemoryStore()
    assert admit(store, _task("a", sig="same"), s_base=5, k=2, success=True).admitted
    assert admit(store, _task("b", sig="same"), s_base=5, k=2, success=True).admitted  # not full yet
    verdict = admit(store, _task("c", sig="same"), s_base=5, k=2, success=True)
    assert not verdict.admitted and "duplicate" in verdict.reason
    assert admit(store, _task("d", sig="other"), s_base=5, k=2, success=True).admitted
