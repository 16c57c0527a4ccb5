"""Stale entries checked again: an entry validated by another twin (another robot model, limits, family
version or validator) is re-validated in this one from its scene, as it is; it keeps its place if its plan still
passes, and leaves the cache if not."""

from __future__ import annotations

from sim.runner import Cell
from sim.validate import validate_plan
from worker.engine.store import CacheStore


def revalidate(store: CacheStore, cell: Cell, task_id: str) -> str | None:
    """None if the entry's plan passes in this twin (it is stamped with this twin's fingerprint); else why it
    failed (the entry is removed)."""
    task = store.get(task_id)
    if task is None:
        return "no such entry"
    verdict = validate_plan(cell, cell.family.stated(task.spec), task.plan)
    if verdict.ok:
        store.restamp(task_id, cell.fingerprint)
        return None
    store.remove(task_id)
    return verdict.summary()
