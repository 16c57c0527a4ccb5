"""Cache statistics per family of one tenant (or of all, for an operator), read from SQL (the truth for every
process): what the cache holds, how often it hits, what the LLM cost, and planning time by source. Task numbers
come from the tallies the workers keep as jobs commit (worker/storage/tallies.py), so a call costs
O(families), not O(jobs)."""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from service.families import families
from service.public import CacheStats, FamilyStats, Percentiles, TopEntry
from worker.storage import tallies
from worker.storage.models import ACTIVE_JOBS, ApiKeyRow, CacheEntryRow, JobRow, StatCounterRow

TOP = 5
QUANTILES = (0.5, 0.95)


def _percentiles(t: tallies.Tallies, source: str) -> Percentiles:
    """p50 and p95 read from the source's histogram (exact to within a bucket); of one task, its own time."""
    count = int(t.cumulative(source)[-1][1])
    if not count:
        return Percentiles(count=0, p50=None, p95=None)
    if count == 1:  # the sum is the one value: no bucket needs reading
        one = round(t.sums.get(source, 0.0), 4)
        return Percentiles(count=1, p50=one, p95=one, exact=True)
    p50, p95 = (None if (v := t.quantile(source, q)) is None else round(v, 4) for q in QUANTILES)  # not None: count > 1
    return Percentiles(count=count, p50=p50, p95=p95)


@dataclass(frozen=True)
class Totals:
    """One family's finished tasks, from its tallies."""

    hits: int = 0  # tasks that succeeded with a cached reference
    misses: int = 0
    failed_reuses: int = 0  # tasks that found a reference and failed nonetheless
    global_hits: int = 0
    near_misses: int = 0
    llm_calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    llm_tasks: int = 0  # planned by the LLM alone
    llm_tokens_mean: float = 0.0
    llm_time_mean_s: float = 0.0
    hit_time_mean_s: float = 0.0


def totals_of(t: tallies.Tallies) -> Totals:
    """The Totals of one family's tallies (means from sums and counts)."""
    llm, hits = t.n("llm_tasks"), t.n("hits")
    return Totals(hits=hits, misses=t.n("misses"), failed_reuses=t.n("failed_reuses"), global_hits=t.n("global_hits"),
                  near_misses=t.n("near_misses"),
                  llm_calls=t.n("llm_calls"), prompt_tokens=t.n("prompt_tokens"),
                  completion_tokens=t.n("completion_tokens"), llm_tasks=llm,
                  llm_tokens_mean=t.counters.get("llm_tokens", 0.0) / llm if llm else 0.0,
                  llm_time_mean_s=t.counters.get("llm_time_s", 0.0) / llm if llm else 0.0,
                  hit_time_mean_s=t.counters.get("hit_time_s", 0.0) / hits if hits else 0.0)


def tenant_names(s: Session) -> list[str]:
    """Every tenant that has a key, an entry or a counted task."""
    return sorted({t for table in (ApiKeyRow, CacheEntryRow, StatCounterRow)
                   for t in s.execute(select(table.tenant).distinct()).scalars()})


def _of(tenant: str | None) -> tuple:
    """The condition on cache entries that keeps the tenant's (none: every tenant's)."""
    return () if tenant is None else (CacheEntryRow.tenant == tenant,)


def entry_counts(s: Session, k_of: Callable[[str], int], tenant: str | None = None) -> dict[str, tuple[int, int, int]]:
    """Per registered family: entries in the tenant's (None: every tenant's) global table, the sum of their
    frequencies, and how many are in the cache tables (each tenant's top k), from one grouped query."""
    out: dict[str, tuple[int, int, int]] = {}
    for f, n, fs in s.execute(select(CacheEntryRow.family, func.count(), func.sum(CacheEntryRow.frequency))
                              .where(CacheEntryRow.family.in_(sorted(families())), *_of(tenant))
                              .group_by(CacheEntryRow.tenant, CacheEntryRow.family)):
        had = out.get(f, (0, 0, 0))
        out[f] = (had[0] + n, had[1] + int(fs or 0), had[2] + min(k_of(f), n))
    return out


def job_counts(s: Session, read: dict[str, tallies.Tallies] | None = None,
               tenant: str | None = None) -> dict[str, dict[str, int]]:
    """Per family: the tenant's (None: every tenant's) tasks by status. Queued and running ones are counted in
    the jobs table (an index on status keeps that to the live jobs); succeeded from the tallies, and failed is
    what remains of the tasks created."""
    read = tallies.read(s.connection(), tenant) if read is None else read
    out: dict[str, dict[str, int]] = defaultdict(dict)
    live = select(JobRow.family, JobRow.status, JobRow.kind, func.count()).where(ACTIVE_JOBS)
    if tenant is not None:
        live = live.where(JobRow.tenant == tenant)
    for f, status, kind, n in s.execute(live  # ACTIVE_JOBS as the partial index says it; kind is not
                                        .group_by(JobRow.family, JobRow.status, JobRow.kind)):  # filtered in SQL,
        if kind == "task":  # so that no planner prefers the index on kind, which holds every job
            out[f][status] = n
    for f, t in read.items():
        succeeded = t.n("succeeded")
        failed = t.n("tasks") - succeeded - sum(out[f].values())
        out[f].update({k: v for k, v in (("succeeded", succeeded), ("failed", failed)) if v > 0})
    return {f: v for f, v in out.items() if v}


def stale_counts(s: Session, tenant: str | None = None) -> dict[str, int]:
    """Per family, the tenant's (None: every tenant's) entries whose twin fingerprint is not the workers' (one
    count per family)."""
    out = {}
    for name, facts in families().items():
        out[name] = s.execute(select(func.count()).where(
            CacheEntryRow.family == name, CacheEntryRow.fingerprint.is_not(None),
            CacheEntryRow.fingerprint != facts.fingerprint, *_of(tenant))).scalar_one()
    return out


def cache_stats(s: Session, k_of: Callable[[str], int], entries: bool = True,
                tenant: str | None = None) -> CacheStats:
    """Every family's numbers of the tenant (None: of every tenant, summed) from the tallies and the global
    table: O(families), whatever the jobs; `entries`: with the most used entries (ids a key holder may see),
    else aggregates only. The cache table's size is the tenant's top k (summed over tenants for None)."""
    read = tallies.read(s.connection(), tenant)
    counts, statuses, stale = entry_counts(s, k_of, tenant), job_counts(s, read, tenant), stale_counts(s, tenant)
    per_family, top = {}, {}
    for name in sorted(families()):
        n_entries, f_sum, in_tables = counts.get(name, (0, 0, 0))
        tally = read.get(name, tallies.Tallies())
        t = totals_of(tally)
        k = k_of(name)
        per_family[name] = FamilyStats(
            entries=in_tables, k=k, global_table=n_entries, stale=stale.get(name, 0),
            frequency_sum=f_sum, hits=t.hits,
            global_hits=t.global_hits, misses=t.misses, failed_reuses=t.failed_reuses, near_misses=t.near_misses,
            hit_rate=round(t.hits / searched, 4) if (searched := t.hits + t.misses + t.failed_reuses) else None,
            jobs=dict(statuses.get(name, {})), llm_calls=t.llm_calls, prompt_tokens=t.prompt_tokens,
            completion_tokens=t.completion_tokens, tokens_saved_estimate=round(t.hits * t.llm_tokens_mean),
            time_saved_estimate_s=round(t.hits * max(0.0, t.llm_time_mean_s - t.hit_time_mean_s), 2)
            if t.llm_tasks else 0.0,
            planning_time_s={src: _percentiles(tally, src) for src in sorted(tally.buckets)})
        if not entries:
            continue
        top[name] = [TopEntry(id=i, frequency=f, steps=st, pinned=pin) for i, f, st, pin in s.execute(
            select(CacheEntryRow.id, CacheEntryRow.frequency, CacheEntryRow.steps, CacheEntryRow.pinned)
            .where(CacheEntryRow.family == name, *_of(tenant))
            .order_by(CacheEntryRow.pinned.desc(), CacheEntryRow.frequency.desc(), CacheEntryRow.id).limit(TOP))]
    return CacheStats(families=per_family, top_entries=top)
