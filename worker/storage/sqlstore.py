"""The cache store in SQL (the global table with frequencies; the cache table is its top k per family), one
tenant's view of it (every read and write names the tenant), read through the tenant's Redis hot table when one
is configured. Frequency updates are single UPDATE statements,
so concurrent workers never lose a hit, and they are written through to Redis."""

from __future__ import annotations

import logging
import time
import uuid
from collections.abc import Callable, Iterable, Iterator
from typing import Any, TypeVar

import redis
from sqlalchemy import delete, func, select, update
from sqlalchemy.exc import IntegrityError
from sqlalchemy.orm import Session, sessionmaker

from sim.errors import MecoError
from sim.plan import Plan
from sim.task import TaskSpec
from worker.engine.store import CacheStore
from worker.engine.task_model import CachedTask
from worker.storage.hotcache import HotTable
from worker.storage.models import DEFAULT_TENANT, CacheEntryRow, LfuClockRow, PlanRow

log = logging.getLogger(__name__)
SPEC_BATCH = 500  # ids per IN (...) list: well under SQLite's bound on query parameters
T = TypeVar("T")


class TooManyPins(MecoError):
    """A family already has k pinned entries: one more would push a pinned one out of the cache table."""


def recency_of(row: CacheEntryRow) -> float:
    return row.recency if row.recency is not None else max(row.created_at, row.last_used_at or 0.0)


def task_of(row: CacheEntryRow, plan: PlanRow) -> CachedTask:
    last = -1 if row.last_used_at is None else int(row.last_used_at * 1e6)
    return CachedTask(row.family, TaskSpec.from_dict(row.spec), Plan.from_dict({"steps": plan.steps}), row.steps,
                      row.signature, row.frequency, row.id, int(row.created_at * 1e6), last, row.created_at,
                      row.exact_key or "", row.context_key or "", bool(row.pinned),
                      row.fingerprint or "")


def insert_plan(session: Session, family: str, plan: Plan) -> PlanRow:
    row = PlanRow(id=uuid.uuid4().hex, family=family, steps=plan.to_dict()["steps"], step_count=len(plan.steps),
                  created_at=time.time())
    session.add(row)
    return row


def insert_entry(session: Session, task: CachedTask, plan_id: str, tenant: str,
                 job_id: str | None = None) -> CacheEntryRow:
    now = time.time()
    row = CacheEntryRow(id=task.id, tenant=tenant, family=task.family, signature=task.signature,
                        spec=task.spec.to_dict(), plan_id=plan_id, steps=task.steps, frequency=task.frequency,
                        created_at=now, last_used_at=None, job_id=job_id, exact_key=task.exact_key or None, recency=now,
                        context_key=task.context_key or None, pinned=task.pinned,
                        fingerprint=task.fingerprint or None)
    session.add(row)
    return row


def increment_entry(session: Session, tenant: str, task_id: str) -> tuple[str, int, float, bool] | None:
    """f += 1 in one statement; returns (family, new f, recency, pinned) or None if the tenant has no such entry
    (it was deleted)."""
    now = time.time()
    row = session.execute(update(CacheEntryRow).where(CacheEntryRow.tenant == tenant, CacheEntryRow.id == task_id)
                          .values(frequency=CacheEntryRow.frequency + 1, last_used_at=now, recency=now)
                          .returning(CacheEntryRow.family, CacheEntryRow.frequency, CacheEntryRow.pinned)).first()
    return None if row is None else (row[0], row[1], now, bool(row[2]))


def count_hits(session: Session, tenant: str, family: str, n: int, period: int) -> bool:
    """Advance the tenant's family's LFU clock by `n` hits; each time it passes a multiple of `period`, every f
    of the tenant's family is halved (LFU aging: what was popular once fades unless it keeps being used).
    period 0: no aging (the paper's plain LFU). True if the frequencies were halved."""
    if period <= 0 or n <= 0:
        return False
    clock = (LfuClockRow.tenant == tenant, LfuClockRow.family == family)
    hits = session.execute(update(LfuClockRow).where(*clock)
                           .values(hits=LfuClockRow.hits + n).returning(LfuClockRow.hits)).scalar()
    if hits is None:
        try:
            with session.begin_nested():
                session.add(LfuClockRow(tenant=tenant, family=family, hits=n))
            hits = n
        except IntegrityError:  # another worker made the clock first
            hits = session.execute(update(LfuClockRow).where(*clock)
                                   .values(hits=LfuClockRow.hits + n).returning(LfuClockRow.hits)).scalar_one()
    if hits // period == (hits - n) // period:
        return False
    session.execute(update(CacheEntryRow).where(CacheEntryRow.tenant == tenant, CacheEntryRow.family == family)
                    .values(frequency=CacheEntryRow.frequency // 2))
    return True


def top_k_query(tenant: str, family: str, k: int):  # noqa: ANN201 (a SQLAlchemy Select)
    return (select(CacheEntryRow.id).where(CacheEntryRow.tenant == tenant, CacheEntryRow.family == family)
            .order_by(CacheEntryRow.pinned.desc(), CacheEntryRow.frequency.desc(), CacheEntryRow.recency.desc(),
                      CacheEntryRow.id).limit(k))


class SqlStore(CacheStore):
    def __init__(self, sessions: sessionmaker[Session], k_of: Callable[[str], int],
                 redis_client: redis.Redis | None = None, tenant: str = DEFAULT_TENANT) -> None:
        self.sessions = sessions
        self.k_of = k_of
        self.tenant = self.scope = tenant
        self.redis_client = redis_client
        self.mine = CacheEntryRow.tenant == tenant
        self.hot = (HotTable(redis_client, self._ranking, self._load, tenant) if redis_client is not None
                    else None)
        self._scoped: dict[str, SqlStore] = {tenant: self}

    def scoped(self, tenant: str) -> SqlStore:
        """The same cache as another tenant sees it (made once per tenant, sharing the sessions and Redis)."""
        if tenant not in self._scoped:
            other = SqlStore(self.sessions, self.k_of, self.redis_client, tenant)
            other._scoped = self._scoped
            self._scoped[tenant] = other
        return self._scoped[tenant]

    def _ranking(self) -> Iterator[tuple[str, str, int, float, bool]]:
        with self.sessions() as s:
            for row in s.execute(select(CacheEntryRow).where(self.mine)).scalars():
                yield row.family, row.id, row.frequency, recency_of(row), bool(row.pinned)

    def _row(self, s: Session, task_id: str, for_update: bool = False) -> CacheEntryRow | None:
        """The tenant's entry of that id (another tenant's is none of its business)."""
        row = s.get(CacheEntryRow, task_id, with_for_update=for_update)
        return row if row is not None and row.tenant == self.tenant else None

    def _load(self, task_id: str) -> CachedTask | None:
        with self.sessions() as s:
            row = self._row(s, task_id)
            return None if row is None else task_of(row, s.get_one(PlanRow, row.plan_id))  # plan_id: a foreign key

    def _hot(self, what: str, fn: Callable[[HotTable], T]) -> T | None:
        """Run fn on the hot table; on a Redis error log it and return None so the caller falls back to SQL."""
        if self.hot is None:
            return None
        try:
            return fn(self.hot)
        except redis.RedisError as e:
            log.warning("Redis unavailable (%s): %s; using SQL", what, e)
            return None

    def add(self, task: CachedTask) -> None:
        with self.sessions.begin() as s:
            plan = insert_plan(s, task.family, task.plan)
            s.flush()
            insert_entry(s, task, plan.id, self.tenant)
        self.publish(task)

    def publish(self, task: CachedTask) -> None:
        """Write a committed entry through to the hot table."""
        self._hot("put", lambda h: h.put(task, time.time()))

    def get(self, task_id: str) -> CachedTask | None:
        task = self._hot("get", lambda h: h.get(task_id))
        return task if task is not None else self._load(task_id)

    def remove(self, task_id: str) -> None:
        self.delete(task_id)

    def forget(self, family: str, task_id: str) -> None:
        """Drop an entry a committed job deleted from the hot table."""
        self._hot("remove", lambda h: h.remove(family, task_id))

    def delete(self, task_id: str) -> bool:
        with self.sessions.begin() as s:
            row = self._row(s, task_id)
            if row is None:
                return False
            family = row.family
            s.execute(delete(CacheEntryRow).where(CacheEntryRow.id == task_id))
        self.forget(family, task_id)
        return True

    def global_table(self, family: str) -> list[CachedTask]:
        with self.sessions() as s:
            rows = s.execute(select(CacheEntryRow, PlanRow).join(PlanRow, PlanRow.id == CacheEntryRow.plan_id)
                             .where(self.mine, CacheEntryRow.family == family)).all()
            return [task_of(e, p) for e, p in rows]

    def exact_ids(self, family: str, key: str) -> list[str]:
        with self.sessions() as s:
            return list(s.execute(select(CacheEntryRow.id).where(self.mine, CacheEntryRow.family == family,
                                                                 CacheEntryRow.exact_key == key)
                                  .order_by(CacheEntryRow.id)).scalars())

    def context_ids(self, family: str, key: str, among: Iterable[str] | None = None) -> list[str]:
        if among is not None:  # by primary key: where most entries share the key, its index would scan them all
            with self.sessions() as s:
                rows = s.execute(select(CacheEntryRow.id, CacheEntryRow.family, CacheEntryRow.context_key)
                                 .where(self.mine, CacheEntryRow.id.in_(list(among)))).all()
            return sorted(i for i, f, k in rows if f == family and k == key)
        q = select(CacheEntryRow.id).where(self.mine, CacheEntryRow.family == family,
                                           CacheEntryRow.context_key == key)
        with self.sessions() as s:
            return list(s.execute(q.order_by(CacheEntryRow.id)).scalars())

    def nearest_ids(self, family: str, context: str, signature: str, limit: int) -> list[str]:
        same = (self.mine, CacheEntryRow.family == family, CacheEntryRow.context_key == context)
        with self.sessions() as s:
            first = list(s.execute(select(CacheEntryRow.id).where(*same, CacheEntryRow.signature == signature)
                                   .order_by(CacheEntryRow.id).limit(limit)).scalars())
            rest = list(s.execute(select(CacheEntryRow.id).where(*same, CacheEntryRow.signature != signature)
                                  .order_by(CacheEntryRow.id).limit(limit - len(first))).scalars())
        return first + rest

    def _column(self, column: Any, ids: Iterable[str]) -> Iterator[tuple[str, Any]]:
        """(id, value of `column`) of these entries, read SPEC_BATCH ids at a time."""
        ids = list(ids)
        with self.sessions() as s:
            for i in range(0, len(ids), SPEC_BATCH):
                batch = ids[i:i + SPEC_BATCH]
                yield from s.execute(select(CacheEntryRow.id, column).where(self.mine,
                                                                            CacheEntryRow.id.in_(batch)))

    def specs(self, ids: Iterable[str]) -> dict[str, TaskSpec]:
        return {i: TaskSpec.from_dict(spec) for i, spec in self._column(CacheEntryRow.spec, ids)}

    def fingerprints(self, ids: Iterable[str]) -> dict[str, str]:
        return {i: fp or "" for i, fp in self._column(CacheEntryRow.fingerprint, ids)}

    def keyless(self, family: str) -> list[CachedTask]:
        with self.sessions() as s:
            rows = s.execute(select(CacheEntryRow, PlanRow).join(PlanRow, PlanRow.id == CacheEntryRow.plan_id)
                             .where(self.mine, CacheEntryRow.family == family,  # the keys are set together
                                    CacheEntryRow.context_key.is_(None))).all()
            return [task_of(e, p) for e, p in rows]

    def set_keys(self, task_id: str, exact: str, context: str) -> None:
        with self.sessions.begin() as s:
            s.execute(update(CacheEntryRow).where(self.mine, CacheEntryRow.id == task_id)
                      .values(exact_key=exact, context_key=context))
        self._hot("forget", lambda h: h.forget(task_id))

    def cache_ids(self, family: str) -> list[str]:
        ids = self._hot("top", lambda h: h.top(family, self.k_of(family)))
        if ids is not None:
            return ids
        with self.sessions() as s:
            return list(s.execute(top_k_query(self.tenant, family, self.k_of(family))).scalars())

    def cache_signatures(self, family: str) -> list[str]:
        ids = self.cache_ids(family)
        with self.sessions() as s:
            held = dict(s.execute(select(CacheEntryRow.id, CacheEntryRow.signature)
                                  .where(self.mine, CacheEntryRow.id.in_(ids))).all())
        return [held[i] for i in ids if i in held]  # in the cache table's order

    def set_cache_ids(self, family: str, ids: list[str]) -> None:
        """Nothing to store: the cache table is computed from the frequencies on every read."""

    def refresh(self, family: str, k: int) -> list[str]:
        return self.cache_ids(family)

    def increment(self, task_id: str) -> int:
        with self.sessions.begin() as s:
            out = increment_entry(s, self.tenant, task_id)
        if out is None:
            return 0
        self.bumped(task_id, *out)
        return out[1]

    def aged(self, family: str) -> None:
        """The family's frequencies were halved in SQL: the hot ranking is rebuilt from SQL on next read."""
        self._hot("aged", lambda h: h.invalidate())

    def bumped(self, task_id: str, family: str, frequency: int, recency: float, pinned: bool = False) -> None:
        """Write a committed frequency through to the hot table."""
        self._hot("bump", lambda h: h.bump(family, task_id, frequency, recency, pinned))

    def stale_ids(self, family: str, fingerprint: str) -> list[str]:
        with self.sessions() as s:
            return list(s.execute(select(CacheEntryRow.id).where(
                self.mine, CacheEntryRow.family == family, CacheEntryRow.fingerprint.is_not(None),
                CacheEntryRow.fingerprint != fingerprint).order_by(CacheEntryRow.id)).scalars())

    def restamp(self, task_id: str, fingerprint: str) -> None:
        with self.sessions.begin() as s:
            s.execute(update(CacheEntryRow).where(self.mine, CacheEntryRow.id == task_id)
                      .values(fingerprint=fingerprint))
        self._hot("forget", lambda h: h.forget(task_id))

    def pin(self, task_id: str, pinned: bool) -> CachedTask | None:
        """Pin an entry in its family's cache table (or let it compete again); None if the tenant has no such
        entry. At most k entries of a family may be pinned, or a pinned one would fall out of the table:
        TooManyPins."""
        with self.sessions.begin() as s:
            row = self._row(s, task_id, for_update=True)
            if row is None:
                return None
            k = self.k_of(row.family)
            if pinned and not row.pinned:
                count = s.execute(select(func.count()).where(self.mine, CacheEntryRow.family == row.family,
                                                              CacheEntryRow.pinned)).scalar_one()
                if count >= k:
                    raise TooManyPins(f"{count} entries of {row.family} are pinned already, its k: unpin one first")
            row.pinned = pinned

        def repin(h: HotTable) -> None:
            h.forget(task_id)
            h.invalidate()

        self._hot("pin", repin)
        return self.get(task_id)
