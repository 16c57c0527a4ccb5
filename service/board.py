"""What the operators' dashboard reads: the cache stats, each family's per-minute series, the last tasks with
why a miss missed, and which top entries have a picture; and the pictures it asks the workers to render. Every
read is O(families) or a bounded, indexed slice of the jobs."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from sqlalchemy import select
from sqlalchemy.orm import Session, sessionmaker

from service.crud import queued
from service.public import CacheStats
from service.stats import cache_stats
from worker.storage import tallies, thumbnails
from worker.storage.models import JobRow

RECENT = 10  # last tasks shown
MINUTES = 60  # minutes with finished tasks shown in the chart


@dataclass(frozen=True)
class Point:
    """One minute of a family's finished tasks."""

    minute: int  # unix time // 60
    hits: int
    misses: int
    near_misses: int
    tokens_saved: int  # hits x the family's mean tokens of an LLM-planned task (as tokens_saved_estimate)

    @property
    def hit_rate(self) -> float | None:
        return self.hits / (self.hits + self.misses) if self.hits + self.misses else None


@dataclass(frozen=True)
class RecentTask:
    id: str
    family: str
    status: str
    source: str | None
    planning_time_s: float | None
    reference_task: str | None
    why: str | None  # a miss: the search's summary of why nothing fitted
    created_at: float


@dataclass(frozen=True)
class Board:
    stats: CacheStats
    series: dict[str, list[Point]]
    recent: list[RecentTask]
    pictures: set[str]  # top entries whose thumbnail is there
    detailed: bool = True  # with the entries and tasks (a key holder's view); else aggregates only


NO_RECORD = "no search record"


def _why(job: JobRow) -> str | None:
    if not job.memoize or job.source is None or job.reference_task is not None:
        return None
    return (job.search or {}).get("summary") or NO_RECORD


def recent_tasks(s: Session, limit: int = RECENT, tenant: str | None = None) -> list[RecentTask]:
    """The tenant's (None: anyone's) last tasks, newest first (through the index on tenant, kind and creation
    time)."""
    q = select(JobRow).where(JobRow.kind == "task")
    if tenant is not None:
        q = q.where(JobRow.tenant == tenant)
    rows = s.execute(q.order_by(JobRow.created_at.desc()).limit(limit))
    return [RecentTask(j.id, j.family, j.status, j.source, j.planning_time_s, j.reference_task, _why(j),
                       j.created_at) for j in rows.scalars()]


def read_board(s: Session, k_of: Callable[[str], int], entries: bool = True, tenant: str | None = None) -> Board:
    """The tenant's board (None: every tenant's); `entries`: with what names a cell's contents (top entries and
    their pictures, the last tasks), which only a key holder sees; else the aggregates."""
    stats = cache_stats(s, k_of, entries, tenant)
    conn = s.connection()
    series = {}
    for family, st in stats.families.items():
        per_hit = st.tokens_saved_estimate / st.hits if st.hits else 0.0
        series[family] = [Point(m.minute, m.hits, m.misses, m.near_misses, round(m.hits * per_hit))
                          for m in tallies.minutes(conn, family, MINUTES, tenant)]
    top = [e.id for entries in stats.top_entries.values() for e in entries]
    return Board(stats, series, recent_tasks(s, tenant=tenant) if entries else [], thumbnails.rendered(conn, top),
                 entries)


def ask_for_pictures(sm: sessionmaker[Session], entries: dict[str, str], offer: Callable[[str], None],
                     tenant: str) -> int:
    """Queue a render job (the reader's tenant's) for each of these entries (id -> family) that has no picture
    and none coming."""
    jobs = []
    with sm.begin() as s:
        for entry_id in thumbnails.wanted(s.connection(), sorted(entries)):
            jobs.append(queued(s, "thumbnail", tenant, entries[entry_id], payload={"entry_id": entry_id}).id)
    for job_id in jobs:
        offer(job_id)
    return len(jobs)
