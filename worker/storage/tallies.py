"""Running totals of the tasks per tenant and family, kept as jobs are created and commit, so that the cache stats and
/metrics read O(families) rows whatever the number of jobs: counters, a planning-time histogram by source
(Prometheus buckets; percentiles are read from it) and a per-minute series for the dashboard. Every write is
one upsert that adds (`value = value + excluded.value`), so concurrent workers on SQLite and PostgreSQL lose
no count; the keys of a statement are sorted, so two transactions lock the same rows in the same order."""

from __future__ import annotations

import math
import time
from collections import defaultdict
from dataclasses import dataclass, field
from typing import Any

from sqlalchemy import Connection, Table, func, select

from worker.storage.models import JobRow, StatCounterRow, StatMinuteRow, table_of
from worker.storage.session import upsert

# Upper bounds of the planning-time buckets [s]: identical hits take milliseconds, LLM tasks up to minutes.
BUCKETS_S = (0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 7.5,
             10.0, 15.0, 20.0, 30.0, 45.0, 60.0, 90.0, 120.0, 180.0, 300.0, 600.0, 900.0, math.inf)
HISTOGRAM = "planning_seconds"
SUM = "planning_seconds_sum"
FINISHED = ("succeeded", "failed")


def le_label(le: float) -> str:
    """A bucket bound as Prometheus writes it."""
    return "+Inf" if math.isinf(le) else f"{le:g}"


def bucket_of(seconds: float) -> str:
    return le_label(next(le for le in BUCKETS_S if seconds <= le))


@dataclass(frozen=True)
class Finished:
    """What the tallies need of one finished task."""

    family: str
    memoize: bool
    source: str | None  # None: the scene was refused, nothing was planned
    reference_task: str | None
    success: bool
    planning_time_s: float
    llm_calls: int
    prompt_tokens: int
    completion_tokens: int
    near_miss: bool
    finished_at: float


Key = tuple[str, str, str, str]  # family, name, source, le


def increments(t: Finished) -> tuple[dict[Key, float], dict[tuple[str, int], dict[str, int]]]:
    """The counter and per-minute increments of one finished task: the single definition of what is counted,
    used on commit and by the backfill of jobs finished before the tallies existed."""
    f = t.family
    counters: dict[Key, float] = {(f, "succeeded", "", ""): float(t.success)}
    minute: dict[str, int] = {}
    if t.source is not None:
        reused, miss = t.memoize and t.reference_task is not None, t.memoize and t.reference_task is None
        hit = reused and t.success  # a reuse that failed is no hit: it is counted as a failed reuse
        tokens = t.prompt_tokens + t.completion_tokens
        llm = t.source == "llm"
        counters.update({
            (f, "hits", "", ""): float(hit), (f, "misses", "", ""): float(miss),
            (f, "failed_reuses", "", ""): float(reused and not t.success),
            (f, "near_misses", "", ""): float(t.near_miss), (f, "llm_calls", "", ""): float(t.llm_calls),
            (f, "prompt_tokens", "", ""): float(t.prompt_tokens),
            (f, "completion_tokens", "", ""): float(t.completion_tokens),
            (f, "llm_tasks", "", ""): float(llm), (f, "llm_tokens", "", ""): float(tokens if llm else 0),
            (f, "llm_time_s", "", ""): t.planning_time_s if llm else 0.0,
            (f, "hit_time_s", "", ""): t.planning_time_s if hit else 0.0,
            (f, HISTOGRAM, t.source, bucket_of(t.planning_time_s)): 1.0, (f, SUM, t.source, ""): t.planning_time_s})
        minute = {"hits": int(hit), "misses": int(miss), "near_misses": int(t.near_miss), "tokens": tokens}
    return counters, ({(f, int(t.finished_at // 60)): minute} if minute else {})


def _upsert(conn: Connection, table: Table, keys: list[str], rows: list[dict[str, Any]], add: list[str]) -> None:
    if not rows:
        return
    stmt = upsert(conn, table).values(sorted(rows, key=lambda r: tuple(r[k] for k in keys)))
    conn.execute(stmt.on_conflict_do_update(index_elements=keys,
                                            set_={c: table.c[c] + stmt.excluded[c] for c in add}))


def apply(conn: Connection, tenant: str, counters: dict[Key, float],
          minutes: dict[tuple[str, int], dict[str, int]]) -> None:
    """Add these increments to the tenant's tallies (one statement per table)."""
    _upsert(conn, table_of(StatCounterRow), ["tenant", "family", "name", "source", "le"],
            [{"tenant": tenant, "family": f, "name": n, "source": s, "le": le, "value": v}
             for (f, n, s, le), v in counters.items() if v], ["value"])
    _upsert(conn, table_of(StatMinuteRow), ["tenant", "family", "minute"],
            [{"tenant": tenant, "family": f, "minute": m,
              **{c: v.get(c, 0) for c in ("hits", "misses", "near_misses", "tokens")}}
             for (f, m), v in minutes.items()], ["hits", "misses", "near_misses", "tokens"])


def _merge(into: tuple[dict, dict], more: tuple[dict, dict]) -> None:
    for k, v in more[0].items():
        into[0][k] = into[0].get(k, 0.0) + v
    for k, v in more[1].items():
        row = into[1].setdefault(k, {})
        for c, n in v.items():
            row[c] = row.get(c, 0) + n


def finished_of(job: JobRow | Any, sol: Any = None) -> Finished:
    """A task as the tallies see it, from its job row (and, on commit, the solution being written)."""
    search = (getattr(sol, "search", None) if sol is not None else job.search) or {}
    if sol is not None:
        m = sol.metrics
        return Finished(job.family, job.memoize, sol.source, sol.reference_task, sol.success,
                        m.planning_time_s or 0.0, m.llm_calls or 0, m.prompt_tokens or 0, m.completion_tokens or 0,
                        bool(search.get("near_miss")), time.time())
    return Finished(job.family, job.memoize, job.source, job.reference_task, job.status == "succeeded",
                    job.planning_time_s or 0.0, job.llm_calls or 0, job.prompt_tokens or 0,
                    job.completion_tokens or 0, bool(search.get("near_miss")), job.finished_at or job.created_at)


def record_finished(conn: Connection, job: JobRow, sol: Any) -> None:
    """Count a task whose outcome is being committed, in the same transaction (worker/jobs/run.py `commit`)."""
    apply(conn, job.tenant, *increments(finished_of(job, sol)))


def record_created(conn: Connection, tenant: str, family: str) -> None:
    """Count a new task, in the transaction that inserts its row (tasks - succeeded - queued - running = failed)."""
    apply(conn, tenant, {(family, "tasks", "", ""): 1.0}, {})


def record_credit(conn: Connection, tenant: str, family: str) -> None:
    """Count a miss that the global-table search credited to an entry further down (a global hit)."""
    apply(conn, tenant, {(family, "global_hits", "", ""): 1.0}, {})


def backfill(conn: Connection, batch: int = 5000) -> None:
    """Tally every task row in one pass (jobs finished before the tallies existed; the migration runs it once)."""
    totals: dict[str, tuple[dict, dict]] = defaultdict(lambda: ({}, {}))
    cols = [JobRow.tenant, JobRow.family, JobRow.memoize, JobRow.source, JobRow.reference_task, JobRow.status,
            JobRow.planning_time_s, JobRow.llm_calls, JobRow.prompt_tokens, JobRow.completion_tokens,
            JobRow.search, JobRow.finished_at, JobRow.created_at, JobRow.credited_task]
    for row in conn.execute(select(*cols).where(JobRow.kind == "task").execution_options(yield_per=batch)):
        total = totals[row.tenant]
        key = (row.family, "tasks", "", "")
        total[0][key] = total[0].get(key, 0.0) + 1
        if row.credited_task is not None:
            key = (row.family, "global_hits", "", "")
            total[0][key] = total[0].get(key, 0.0) + 1
        if row.status in FINISHED:
            _merge(total, increments(finished_of(row)))
    for tenant, total in sorted(totals.items()):
        apply(conn, tenant, *total)


@dataclass
class Tallies:
    """One family's tallies as read: counters by name, histogram buckets and sums by source."""

    counters: dict[str, float] = field(default_factory=dict)
    buckets: dict[str, dict[str, float]] = field(default_factory=lambda: defaultdict(dict))  # source -> le -> n
    sums: dict[str, float] = field(default_factory=dict)  # source -> seconds

    def n(self, name: str) -> int:
        return int(round(self.counters.get(name, 0.0)))

    def cumulative(self, source: str) -> list[tuple[str, float]]:
        """The source's buckets as Prometheus exposes them: (le, observations <= le), every bound listed."""
        out, acc = [], 0.0
        for le in BUCKETS_S:
            acc += self.buckets[source].get(le_label(le), 0.0)
            out.append((le_label(le), acc))
        return out

    def quantile(self, source: str, q: float) -> float | None:
        """Prometheus' histogram_quantile: linear within the bucket holding the q-th observation."""
        cum = self.cumulative(source)
        count = cum[-1][1]
        if count == 0:
            return None
        rank, lower, below = q * count, 0.0, 0.0
        for (_, acc), le in zip(cum, BUCKETS_S, strict=True):
            if acc >= rank and acc > below:
                if math.isinf(le):
                    return lower
                return lower + (le - lower) * (rank - below) / (acc - below)
            lower, below = (lower if math.isinf(le) else le), acc
        return lower


def read(conn: Connection, tenant: str | None = None) -> dict[str, Tallies]:
    """Every family's tallies of the tenant (None: of all tenants, summed): one query over O(families x
    (counters + sources x buckets)) rows per tenant."""
    return {f: t for (_, f), t in read_by_tenant(conn, tenant, merged=True).items()}


def read_by_tenant(conn: Connection, tenant: str | None = None,
                   merged: bool = False) -> dict[tuple[str, str], Tallies]:
    """(tenant, family) -> its tallies, of one tenant or (None) every one; `merged`: all tenants under ""."""
    out: dict[tuple[str, str], Tallies] = defaultdict(Tallies)
    q = select(StatCounterRow.tenant, StatCounterRow.family, StatCounterRow.name, StatCounterRow.source,
               StatCounterRow.le, StatCounterRow.value)
    if tenant is not None:
        q = q.where(StatCounterRow.tenant == tenant)
    for who, f, name, source, le, value in conn.execute(q):
        t = out["" if merged else who, f]
        if name == HISTOGRAM:
            t.buckets[source][le] = t.buckets[source].get(le, 0.0) + value
        elif name == SUM:
            t.sums[source] = t.sums.get(source, 0.0) + value
        else:
            t.counters[name] = t.counters.get(name, 0.0) + value
    return out


@dataclass(frozen=True)
class Minute:
    """One minute of a family's finished tasks, as the dashboard charts it."""

    minute: int
    hits: int
    misses: int
    near_misses: int
    tokens: int


def minutes(conn: Connection, family: str, last: int = 60, tenant: str | None = None) -> list[Minute]:
    """The family's last `last` minutes that saw a finished task of the tenant (None: any), oldest first:
    (minute, hits, misses, near_misses, tokens)."""
    q = select(StatMinuteRow.minute, func.sum(StatMinuteRow.hits), func.sum(StatMinuteRow.misses),
               func.sum(StatMinuteRow.near_misses), func.sum(StatMinuteRow.tokens)).where(
        StatMinuteRow.family == family)
    if tenant is not None:
        q = q.where(StatMinuteRow.tenant == tenant)
    rows = conn.execute(q.group_by(StatMinuteRow.minute).order_by(StatMinuteRow.minute.desc()).limit(last))
    return [Minute(*(int(v or 0) for v in r)) for r in reversed(rows.all())]
