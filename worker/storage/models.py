"""The SQL tables. The schema is made by the Alembic migrations in `migrations/`, never by create_all."""

from __future__ import annotations

from typing import Any, cast

from sqlalchemy import (
    JSON,
    Boolean,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Table,
    Text,
    false,
    text,
    true,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column

# The live jobs: a partial index on them keeps counting them O(live jobs), however many have finished.
ACTIVE_JOBS = text("status IN ('queued', 'running')")
DEFAULT_TENANT = "default"  # the embedded default's one tenant, and the owner of every row from before tenants


def tenant_column() -> Mapped[str]:
    """Whose row it is (service/security.py): set by the code that makes the row; the server default is for
    rows from before tenants and for inserts that do not name one (no Python default, so an insert written for
    an older revision's table still runs)."""
    return mapped_column(String(64), server_default=DEFAULT_TENANT)


class Base(DeclarativeBase):
    pass


def table_of(model: type[Base]) -> Table:
    """A model's table, for Core statements (SQLAlchemy types `__table__` as any FromClause)."""
    return cast(Table, model.__table__)


class PlanRow(Base):
    """An executed plan: steps of actions, waypoints and joint trajectories, shared by a job and its cache entry."""

    __tablename__ = "plans"
    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    family: Mapped[str] = mapped_column(String(64))
    steps: Mapped[list[Any]] = mapped_column(JSON)
    step_count: Mapped[int] = mapped_column(Integer)
    created_at: Mapped[float] = mapped_column(Float)


class JobRow(Base):
    """One submitted job and, once a worker finished it, its outcome: a task (kind "task": plan it), a plan
    validation ("validate": check `payload`'s plan on `spec`, the verdict in `result`) or a MeCoBench scenario
    ("scenario": a task of `payload`'s mode and seed, made against the live cache, in `result`). `attempt`
    fences a worker whose lease ran out: only the attempt that claimed the job last may write its result."""

    __tablename__ = "jobs"
    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    tenant: Mapped[str] = tenant_column()
    kind: Mapped[str] = mapped_column(String(16), default="task", server_default="task")
    family: Mapped[str] = mapped_column(String(64))
    spec: Mapped[dict[str, Any]] = mapped_column(JSON)
    planner: Mapped[str] = mapped_column(String(32))
    memoize: Mapped[bool] = mapped_column(Boolean)
    search_cache: Mapped[bool] = mapped_column(Boolean, default=True, server_default=true())
    admit: Mapped[bool] = mapped_column(Boolean, default=True, server_default=true())
    status: Mapped[str] = mapped_column(String(16))
    attempt: Mapped[int] = mapped_column(Integer, default=0)
    lease_until: Mapped[float | None] = mapped_column(Float, nullable=True)
    source: Mapped[str | None] = mapped_column(String(16), nullable=True)
    reference_task: Mapped[str | None] = mapped_column(String(32), nullable=True)
    credited_task: Mapped[str | None] = mapped_column(String(32), nullable=True)
    similarity: Mapped[float | None] = mapped_column(Float, nullable=True)
    plan_id: Mapped[str | None] = mapped_column(ForeignKey("plans.id"), nullable=True)
    metrics: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    planning_time_s: Mapped[float | None] = mapped_column(Float, nullable=True)
    llm_calls: Mapped[int | None] = mapped_column(Integer, nullable=True)
    prompt_tokens: Mapped[int | None] = mapped_column(Integer, nullable=True)
    completion_tokens: Mapped[int | None] = mapped_column(Integer, nullable=True)
    admitted: Mapped[bool | None] = mapped_column(Boolean, nullable=True)
    error: Mapped[str | None] = mapped_column(Text, nullable=True)
    error_code: Mapped[str | None] = mapped_column(String(32), nullable=True)  # sim.errors.ErrorCode
    payload: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    result: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    settled: Mapped[dict[str, float] | None] = mapped_column(JSON, nullable=True)
    seed: Mapped[int] = mapped_column(Integer, default=0, server_default="0")
    search: Mapped[dict[str, Any] | None] = mapped_column(JSON, nullable=True)
    created_at: Mapped[float] = mapped_column(Float)
    started_at: Mapped[float | None] = mapped_column(Float, nullable=True)
    finished_at: Mapped[float | None] = mapped_column(Float, nullable=True)

    def given(self) -> dict[str, Any]:
        """The payload of a job that has one (a validation, scenario, thumbnail or import: queued() writes it)."""
        if self.payload is None:
            raise TypeError(f"{self.kind} job {self.id} has no payload")
        return self.payload

    __table_args__ = (Index("ix_jobs_status", "status"), Index("ix_jobs_family_status", "family", "status"),
                      Index("ix_jobs_kind_created_at", "kind", "created_at"),
                      Index("ix_jobs_tenant_kind_created_at", "tenant", "kind", "created_at"),
                      Index("ix_jobs_active", "family", "status", "kind", sqlite_where=ACTIVE_JOBS,
                            postgresql_where=ACTIVE_JOBS))


class CacheEntryRow(Base):
    """The global table: every admitted task with its frequency f(T); the cache table is its top k per tenant and
    family (a tenant's tasks never see another's entries)."""

    __tablename__ = "cache_entries"
    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    tenant: Mapped[str] = tenant_column()
    family: Mapped[str] = mapped_column(String(64))
    signature: Mapped[str] = mapped_column(String(32))
    spec: Mapped[dict[str, Any]] = mapped_column(JSON)
    plan_id: Mapped[str] = mapped_column(ForeignKey("plans.id"))
    steps: Mapped[int] = mapped_column(Integer)
    frequency: Mapped[int] = mapped_column(Integer, default=0)
    created_at: Mapped[float] = mapped_column(Float)
    last_used_at: Mapped[float | None] = mapped_column(Float, nullable=True)
    job_id: Mapped[str | None] = mapped_column(String(32), unique=True, nullable=True)
    exact_key: Mapped[str | None] = mapped_column(String(40), nullable=True)  # the scene exactly: identity
    context_key: Mapped[str | None] = mapped_column(String(40), nullable=True)  # what similarity needs to match
    recency: Mapped[float | None] = mapped_column(Float, nullable=True)  # last use, else creation: LFU's tie-break
    # An operator's trusted entry: in the cache table whatever its frequency, never evicted by LFU
    pinned: Mapped[bool] = mapped_column(Boolean, default=False, server_default=false())
    # The twin that validated it (sim/fingerprint.py); another twin serves it only once it is validated again
    fingerprint: Mapped[str | None] = mapped_column(String(24), nullable=True)

    __table_args__ = (Index("ix_cache_entries_tenant_family_frequency", "tenant", "family", "frequency"),
                      Index("ix_cache_entries_tenant_family_rank", "tenant", "family", "pinned", "frequency",
                            "recency"),
                      Index("ix_cache_entries_tenant_family_exact_key", "tenant", "family", "exact_key"),
                      Index("ix_cache_entries_tenant_family_context_key", "tenant", "family", "context_key"))


class LfuClockRow(Base):
    """Per tenant and family, the hits counted so far: with LFU aging on, every `lfu_aging_hits`-th hit halves
    every f."""

    __tablename__ = "lfu_clocks"
    tenant: Mapped[str] = mapped_column(String(64), primary_key=True)
    family: Mapped[str] = mapped_column(String(64), primary_key=True)
    hits: Mapped[int] = mapped_column(Integer, default=0)


class ApiKeyRow(Base):
    """An API key, stored as its SHA-256 (keys are 32 random bytes, so a fast hash is enough), and its tenant."""

    __tablename__ = "api_keys"
    id: Mapped[str] = mapped_column(String(32), primary_key=True)
    tenant: Mapped[str] = tenant_column()
    prefix: Mapped[str] = mapped_column(String(16))
    digest: Mapped[str] = mapped_column(String(64), unique=True)
    role: Mapped[str] = mapped_column(String(16))
    created_at: Mapped[float] = mapped_column(Float)


class StatCounterRow(Base):
    """A tenant's family's running total of one quantity, kept as jobs commit (worker/storage/tallies.py):
    counters (`source`, `le` empty) and planning-time histogram buckets (by source; `le` the bucket's bound)."""

    __tablename__ = "stat_counters"
    tenant: Mapped[str] = mapped_column(String(64), primary_key=True)
    family: Mapped[str] = mapped_column(String(64), primary_key=True)
    name: Mapped[str] = mapped_column(String(32), primary_key=True)
    source: Mapped[str] = mapped_column(String(16), primary_key=True, default="")
    le: Mapped[str] = mapped_column(String(16), primary_key=True, default="")
    value: Mapped[float] = mapped_column(Float, default=0.0)


class StatMinuteRow(Base):
    """A tenant's family's finished tasks per minute (minute = unix time // 60): the dashboard's series."""

    __tablename__ = "stat_minutes"
    tenant: Mapped[str] = mapped_column(String(64), primary_key=True)
    family: Mapped[str] = mapped_column(String(64), primary_key=True)
    minute: Mapped[int] = mapped_column(Integer, primary_key=True)
    hits: Mapped[int] = mapped_column(Integer, default=0)
    misses: Mapped[int] = mapped_column(Integer, default=0)
    near_misses: Mapped[int] = mapped_column(Integer, default=0)
    tokens: Mapped[int] = mapped_column(Integer, default=0)


class EntryThumbnailRow(Base):
    """A picture of a cache entry's scene for the dashboard, rendered by a worker (job kind "thumbnail"): the row
    is written when the render is asked for (`png` empty until the worker has drawn it)."""

    __tablename__ = "entry_thumbnails"
    entry_id: Mapped[str] = mapped_column(String(32), primary_key=True)
    png: Mapped[bytes | None] = mapped_column(LargeBinary, nullable=True)
    requested_at: Mapped[float] = mapped_column(Float)
    rendered_at: Mapped[float | None] = mapped_column(Float, nullable=True)
