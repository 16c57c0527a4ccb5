"""Selective caching (paper, section 3.5): LFU over the global table, at most k entries per family in the
cache table, admission only for plans with S <= S_base, de-duplication by signature once the table is full."""

from __future__ import annotations

from dataclasses import dataclass

from worker.engine.store import CacheStore
from worker.engine.task_model import CachedTask


@dataclass(frozen=True)
class Admission:
    admitted: bool
    reason: str


def record_hit(store: CacheStore, reference: CachedTask, k: int) -> int:
    """f(reference) += 1 in the global table, then the cache table is recomputed."""
    f = store.increment(reference.id)
    store.refresh(reference.family, k)
    return f


def admit_fifo(store: CacheStore, task: CachedTask, k: int, success: bool) -> Admission:
    """Our variant of the ablation without selective caching (`no-selective-fifo`, not the paper's): every
    successful task is admitted with no S <= S_base test and no de-duplication, and the oldest entries leave
    first once the family holds k (FIFO)."""
    if not success:
        return Admission(False, "the task failed")
    older = sorted((t for t in store.global_table(task.family) if not t.pinned), key=lambda t: (t.created_at, t.id))
    for old in older[:max(0, len(older) + 1 - k)]:
        store.remove(old.id)
    store.add(task)
    store.refresh(task.family, k)
    return Admission(True, "admitted (no selective caching, FIFO at k)")


def admit(store: CacheStore, task: CachedTask, s_base: int | None, k: int, success: bool) -> Admission:
    """Put a solved task into the global table if it is worth reusing, and recompute the cache table (LFU's
    top k). `s_base` None: the paper's ablation without selective caching (appendix A.2), every success stored
    with no S <= S_base test and no de-duplication, so the cache table may fill with copies of one task."""
    if not success:
        return Admission(False, "the task failed")
    if s_base is not None:
        if task.steps > s_base:
            return Admission(False, f"effective step count S={task.steps} > S_base={s_base}")
        held = store.cache_signatures(task.family)
        if len(held) >= k and task.signature in held:
            return Admission(False, f"duplicate of a cached task (signature {task.signature})")
    store.add(task)
    store.refresh(task.family, k)
    return Admission(True, "admitted" if s_base is not None else "admitted (no selective caching)")
