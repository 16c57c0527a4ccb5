"""Where cached tasks live: the store interface (global table with frequencies, and the per-family cache
table) and the in-memory implementation; `worker/sqlstore.py` keeps them in SQL with a Redis hot table."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections import OrderedDict
from collections.abc import Iterable

from sim.task import TaskSpec
from worker.engine.task_model import CachedTask


def top_k(tasks: list[CachedTask], k: int) -> list[str]:
    """The cache table: the pinned tasks, then the most frequently used; ties go to the most recently used or
    added."""
    ranked = sorted(tasks, key=lambda t: (not t.pinned, -t.frequency, -t.recency, t.id))
    return [t.id for t in ranked[:k]]


class CacheStore(ABC):
    """The global table (every admitted task with its f) and, per family, the cache table (a list of ids)."""

    scope = ""  # whose cache this is (a tenant's, in SQL): what a solver keeps about a cache is kept per scope

    @abstractmethod
    def add(self, task: CachedTask) -> None: ...

    @abstractmethod
    def get(self, task_id: str) -> CachedTask | None: ...

    @abstractmethod
    def remove(self, task_id: str) -> None: ...

    @abstractmethod
    def global_table(self, family: str) -> list[CachedTask]: ...

    @abstractmethod
    def cache_ids(self, family: str) -> list[str]: ...

    @abstractmethod
    def set_cache_ids(self, family: str, ids: list[str]) -> None: ...

    @abstractmethod
    def increment(self, task_id: str) -> int:
        """f(T) += 1, atomically; returns the new value."""

    def refresh(self, family: str, k: int) -> list[str]:
        """Recompute the cache table: the k most frequently used tasks."""
        ids = top_k(self.global_table(family), k)
        self.set_cache_ids(family, ids)
        return ids

    def fingerprints(self, ids: Iterable[str]) -> dict[str, str]:
        """Each entry's twin fingerprint as stored now (a worker's decoded copy may predate a revalidation)."""
        return {i: t.fingerprint for i in ids if (t := self.get(i)) is not None}

    def stale_ids(self, family: str, fingerprint: str) -> list[str]:
        """Ids of the family's entries validated by another twin than the one with this fingerprint."""
        return sorted(t.id for t in self.global_table(family) if t.fingerprint not in ("", fingerprint))

    def restamp(self, task_id: str, fingerprint: str) -> None:
        """The entry was validated again, in the twin with this fingerprint."""
        task = self.get(task_id)
        if task is not None:
            task.fingerprint = fingerprint

    def exact_ids(self, family: str, key: str) -> list[str]:
        """Ids of global-table tasks with this exact key (where an identical task would be), in id order."""
        return sorted(t.id for t in self.global_table(family) if t.exact_key == key)

    def context_ids(self, family: str, key: str, among: Iterable[str] | None = None) -> list[str]:
        """Ids of global-table tasks with this context key (of those in `among`, if given), in id order."""
        ids = None if among is None else set(among)
        return sorted(t.id for t in self.global_table(family)
                      if t.context_key == key and (ids is None or t.id in ids))

    def nearest_ids(self, family: str, context: str, signature: str, limit: int) -> list[str]:
        """At most `limit` ids of global-table tasks with this context key: those with this canonical signature
        (the same scene on the canonical grid) first, then the others, each in id order."""
        tasks = sorted((t for t in self.global_table(family) if t.context_key == context),
                       key=lambda t: (t.signature != signature, t.id))
        return [t.id for t in tasks[:limit]]

    def specs(self, ids: Iterable[str]) -> dict[str, TaskSpec]:
        """The scenes of these tasks without their plans: enough to rank candidates before loading any."""
        return {i: t.spec for i in ids if (t := self.get(i)) is not None}

    def keyless(self, family: str) -> list[CachedTask]:
        """Tasks stored before the keys existed (the keys need the family, which only a worker loads)."""
        return [t for t in self.global_table(family) if not t.context_key]

    def set_keys(self, task_id: str, exact: str, context: str) -> None:
        task = self.get(task_id)
        if task is not None:
            task.exact_key, task.context_key = exact, context

    def cache_table(self, family: str) -> list[CachedTask]:
        return [t for t in (self.get(i) for i in self.cache_ids(family)) if t is not None]

    def cache_signatures(self, family: str) -> list[str]:
        """The cache table's signatures, one an entry: what admission's de-duplication reads, without the
        plans (decoding Make Sandwich's 700 took 5 s of every admitted task)."""
        return [t.signature for t in self.cache_table(family)]


class InMemoryStore(CacheStore):
    def __init__(self) -> None:
        self._tasks: dict[str, CachedTask] = {}
        self._cache: dict[str, list[str]] = {}

    def add(self, task: CachedTask) -> None:
        self._tasks[task.id] = task

    def get(self, task_id: str) -> CachedTask | None:
        return self._tasks.get(task_id)

    def remove(self, task_id: str) -> None:
        task = self._tasks.pop(task_id, None)
        if task is not None:
            self._cache[task.family] = [i for i in self._cache.get(task.family, []) if i != task_id]

    def global_table(self, family: str) -> list[CachedTask]:
        return [t for t in self._tasks.values() if t.family == family]

    def cache_ids(self, family: str) -> list[str]:
        return list(self._cache.get(family, []))

    def set_cache_ids(self, family: str, ids: list[str]) -> None:
        self._cache[family] = list(ids)

    def increment(self, task_id: str) -> int:
        task = self._tasks[task_id]
        task.frequency += 1
        task.touch()
        return task.frequency


class DecodedTasks:
    """Cached tasks as a worker decoded them, by id, least recently used dropped first: decoding a plan's
    trajectories costs more than testing it for similarity, and an entry's scene and plan never change (its
    frequency does: read that from the store)."""

    def __init__(self, size: int = 512) -> None:
        self.size = size
        self._tasks: OrderedDict[str, CachedTask] = OrderedDict()

    def peek(self, task_id: str) -> CachedTask | None:
        """The decoded copy, if this worker holds one (the store is not asked)."""
        return self._tasks.get(task_id)

    def get(self, store: CacheStore, task_id: str) -> CachedTask | None:
        if task_id in self._tasks:
            self._tasks.move_to_end(task_id)
            return self._tasks[task_id]
        task = store.get(task_id)
        if task is not None:
            self._tasks[task_id] = task
            if len(self._tasks) > self.size:
                self._tasks.popitem(last=False)
        return task
