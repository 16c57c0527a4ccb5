"""The hot cache table in Redis: per tenant and family a sorted set of entry ids scored by frequency (ties by recency)
and each entry's task as JSON, so workers read the cache table without SQL. SQL stays the truth: the table
is rebuilt from it whenever Redis comes back empty, and a Redis outage only sends reads to SQL."""

from __future__ import annotations

import json
import logging
from collections.abc import Callable, Iterable
from typing import cast

import redis

from worker.engine.task_model import CachedTask

log = logging.getLogger(__name__)
PREFIX = "meco:hot:"  # then the tenant (names have no colon): a tenant's keys are its own


PINNED = 1e9  # added to a pinned entry's score: above every f, so pinned entries rank first


def score(frequency: int, recency_s: float, pinned: bool = False) -> float:
    """f plus a fraction that grows with time (epoch seconds / 1e10 < 1), so ZREVRANGE orders by f, then by
    recency; a pinned entry above all. Both only grow, so ZADD GT keeps the newest score under concurrent
    writers (a pin or an unpin rebuilds the ranking)."""
    return (PINNED if pinned else 0.0) + frequency + recency_s / 1e10


def frequency_of(s: float) -> int:
    return int(s - PINNED if s >= PINNED else s)


class HotTable:
    def __init__(self, client: redis.Redis, ranking: Callable[[], Iterable[tuple[str, str, int, float, bool]]],
                 load: Callable[[str], CachedTask | None], tenant: str) -> None:
        """`ranking` yields (family, id, f, recency, pinned) of every SQL entry of the tenant; `load` reads one of
        its entries from SQL."""
        self.r = client
        self._ranking = ranking
        self._load = load
        self.prefix = f"{PREFIX}{tenant}:"
        self.ready = self.prefix + "ready"  # absent after Redis restarts empty: the next reader rebuilds
        self.lock = self.prefix + "rebuilding"

    def rank_key(self, family: str) -> str:
        return f"{self.prefix}rank:{family}"

    def _ekey(self, task_id: str) -> str:
        return f"{self.prefix}entry:{task_id}"

    def ensure(self) -> None:
        if self.r.exists(self.ready):
            return
        if not self.r.set(self.lock, "1", nx=True, ex=30):
            return  # another process is rebuilding; readers meanwhile see what is there
        try:
            self.rebuild()
        finally:
            self.r.delete(self.lock)

    def rebuild(self) -> int:
        """Load every entry's rank from SQL; task payloads are filled lazily on first read."""
        rows = list(self._ranking())
        pipe = self.r.pipeline()
        for key in self.r.scan_iter(f"{self.prefix}rank:*"):
            pipe.delete(key)
        for family, task_id, f, recency, pinned in rows:
            pipe.zadd(self.rank_key(family), {task_id: score(f, recency, pinned)})
        pipe.set(self.ready, "1")
        pipe.execute()
        log.info("hot cache table rebuilt from SQL: %d entries", len(rows))
        return len(rows)

    def top(self, family: str, k: int) -> list[str]:
        self.ensure()
        # the client does not decode responses and no scores are asked for: the members as bytes
        ids = cast("list[bytes]", self.r.zrevrange(self.rank_key(family), 0, k - 1))
        return [i.decode() for i in ids]

    def get(self, task_id: str) -> CachedTask | None:
        raw = self.r.get(self._ekey(task_id))
        task: CachedTask | None
        if raw is not None:
            task = CachedTask.from_dict(json.loads(raw))
        else:
            task = self._load(task_id)
            if task is None:
                return None
            self.r.set(self._ekey(task_id), json.dumps(task.to_dict()))
        s = self.r.zscore(self.rank_key(task.family), task_id)
        if s is not None:
            task.frequency = max(task.frequency, frequency_of(s))
        return task

    def put(self, task: CachedTask, recency_s: float) -> None:
        pipe = self.r.pipeline()
        pipe.zadd(self.rank_key(task.family), {task.id: score(task.frequency, recency_s, task.pinned)}, gt=True)
        pipe.set(self._ekey(task.id), json.dumps(task.to_dict()))
        pipe.execute()

    def bump(self, family: str, task_id: str, frequency: int, recency_s: float, pinned: bool = False) -> None:
        if self.r.exists(self.ready):
            self.r.zadd(self.rank_key(family), {task_id: score(frequency, recency_s, pinned)}, gt=True)

    def invalidate(self) -> None:
        """SQL changed many ranks at once: rebuild the ranking from it."""
        self.r.delete(self.ready)
        self.ensure()

    def forget(self, task_id: str) -> None:
        """Drop the entry's payload (it changed in SQL); it is read again on next use."""
        self.r.delete(self._ekey(task_id))

    def remove(self, family: str, task_id: str) -> None:
        self.r.zrem(self.rank_key(family), task_id)
        self.r.delete(self._ekey(task_id))
