"""Running one job, the same in a Celery worker and in the embedded process pool: claim the job row with a
lease, do the job's kind of work while the lease is renewed, then write the outcome in one transaction fenced by
the attempt number. A worker that dies mid-job leaves no trace; the job is claimed again once its lease runs out,
so it is neither lost nor cached twice.

Kinds: `task` (solve it with the engine; its hits and admitted entry are committed with its result, and on a
cache-table miss the global table is searched after that commit), `validate` (a plan checked on a scene),
`scenario` (a MeCoBench task generated against the live cache), `thumbnail` (a picture of a cache entry's scene
for the dashboard)."""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable
from dataclasses import asdict, dataclass, replace
from functools import lru_cache

import redis
from sqlalchemy import delete, select, update
from sqlalchemy.orm import Session, sessionmaker

from sim.errors import CodedError, ErrorCode, MecoError, UnknownName
from sim.families import load
from sim.plan import PhaseMark
from sim.render import png_bytes, render
from sim.runner import Cell
from sim.task import SAMPLERS, TaskSpec
from sim.validate import PlanVerdict, StepReason, validate_plan
from worker.engine.engine import Engine, Solution
from worker.engine.plans import plan_from_public, verdict_public
from worker.engine.revalidation import revalidate
from worker.engine.scenarios import NoScenario, scenario
from worker.engine.store import CacheStore
from worker.engine.task_model import CachedTask
from worker.jobs.lease import Lease, changed, claim, fenced
from worker.jobs.notify import publish
from worker.llm.client import ChatClient, LLMError
from worker.storage import thumbnails
from worker.storage.exchange import digest
from worker.storage.models import CacheEntryRow, JobRow
from worker.storage.session import make_engine, redis_client, sessions
from worker.storage.settings import Settings, get_settings
from worker.storage.sqlstore import SqlStore, TooManyPins, count_hits, increment_entry, insert_entry, insert_plan
from worker.storage.tallies import record_credit, record_finished

log = logging.getLogger(__name__)


class JobEffects(CacheStore):
    """Reads go to the real store; the writes a solve makes (hits, an admitted task) wait for the commit."""

    def __init__(self, base: SqlStore) -> None:
        self.base = base
        self.scope = base.scope
        self.hits: list[str] = []
        self.added: list[CachedTask] = []
        self.removed: list[str] = []  # entries FIFO eviction drops (the ablation without selective caching)

    def add(self, task: CachedTask) -> None:
        self.added.append(task)

    def get(self, task_id: str) -> CachedTask | None:
        return self.base.get(task_id)

    def remove(self, task_id: str) -> None:
        self.removed.append(task_id)

    def global_table(self, family: str) -> list[CachedTask]:
        return [t for t in self.base.global_table(family) if t.id not in self.removed]

    def cache_ids(self, family: str) -> list[str]:
        return self.base.cache_ids(family)

    def cache_signatures(self, family: str) -> list[str]:
        return self.base.cache_signatures(family)  # as the base's cache table: the same ids, the same rows

    def exact_ids(self, family: str, key: str) -> list[str]:
        return self.base.exact_ids(family, key)

    def context_ids(self, family: str, key: str, among: Iterable[str] | None = None) -> list[str]:
        return self.base.context_ids(family, key, among)

    def nearest_ids(self, family: str, context: str, signature: str, limit: int) -> list[str]:
        return self.base.nearest_ids(family, context, signature, limit)

    def specs(self, ids: Iterable[str]) -> dict[str, TaskSpec]:
        return self.base.specs(ids)

    def keyless(self, family: str) -> list[CachedTask]:
        return self.base.keyless(family)

    def set_keys(self, task_id: str, exact: str, context: str) -> None:
        self.base.set_keys(task_id, exact, context)

    def set_cache_ids(self, family: str, ids: list[str]) -> None:
        """The cache table is derived from the frequencies; nothing to set."""

    def refresh(self, family: str, k: int) -> list[str]:
        return self.base.cache_ids(family)

    def increment(self, task_id: str) -> int:
        """The frequency the hit will give, read without loading the entry's plan."""
        self.hits.append(task_id)
        with self.base.sessions() as s:
            f = s.execute(select(CacheEntryRow.frequency).where(self.base.mine, CacheEntryRow.id == task_id)).scalar()
        return (f or 0) + self.hits.count(task_id)


@dataclass
class WorkerContext:
    """What one worker process keeps between jobs: the database, the store, the loaded MuJoCo cells."""

    settings: Settings
    sessions: sessionmaker[Session]
    store: SqlStore  # the default tenant's view; a job's is `store.scoped(job.tenant)`
    engine: Engine
    redis: redis.Redis | None = None  # where the end of each job is announced (deployment); None: embedded


def llm_client(settings: Settings) -> ChatClient:
    if not settings.llm_base_url:
        raise MecoError("no LLM endpoint: set MECO_LLM_BASE_URL (meco serve and meco worker start the stand-in)")
    return ChatClient(settings.llm_base_url, settings.llm_model, settings.llm_api_key, timeout_s=settings.llm_timeout_s)


def build_context(settings: Settings) -> WorkerContext:
    sm = sessions(make_engine(settings.sql_url))

    def k_of(family: str) -> int:
        return settings.k(family, load(family).memo.k)

    client = redis_client(settings.redis_url)
    store = SqlStore(sm, k_of, client)
    engine = Engine(llm_client(settings), settings.planner, k_of, settings.llm_task_budget_s,
                    settings.more_references, settings.global_search_s)
    return WorkerContext(settings, sm, store, engine, client)


@lru_cache(maxsize=1)
def context() -> WorkerContext:
    """This process's context, built on first use (after a fork, so no connection is shared)."""
    return build_context(get_settings())


def _spec(job: JobRow) -> TaskSpec:
    """The job's scene: as submitted (every scene parameter stated), or the family's seeded one (the API does
    not load the families)."""
    family = load(job.family)
    if "objects" in job.spec:
        return family.stated(TaskSpec.from_dict(job.spec))
    requested = TaskSpec.from_dict({**job.spec, "objects": {}})  # the robots' start and speed, if stated
    return replace(family.sample(int(job.spec["scene_seed"])), start=requested.start, scaling=requested.scaling)


def commit(ctx: WorkerContext, job: JobRow, attempt: int, spec: TaskSpec, sol: Solution,
           effects: JobEffects) -> bool:
    """Result, hits and admission in one transaction; False if another attempt owns the job now."""
    m = sol.metrics
    store = effects.base
    bumps: list[tuple[str, str, int, float, bool]] = []  # task id, family, f, recency, pinned
    with ctx.sessions.begin() as s:
        plan_id = None
        if sol.source == "identical":  # its plan is its reference's, row and all (plan rows are never deleted)
            plan_id = s.execute(select(CacheEntryRow.plan_id).where(CacheEntryRow.id == sol.reference_task)).scalar()
        if plan_id is None:
            plan_id = insert_plan(s, job.family, sol.plan).id
            s.flush()
        done = changed(s, fenced(job.id, attempt).values(
            status="succeeded" if sol.success else "failed", spec=spec.to_dict(), source=sol.source,
            reference_task=sol.reference_task, similarity=sol.similarity, plan_id=plan_id,
            metrics=asdict(m), planning_time_s=m.planning_time_s, llm_calls=m.llm_calls,
            prompt_tokens=m.prompt_tokens, completion_tokens=m.completion_tokens,
            admitted=bool(sol.admission and sol.admission.admitted), error=sol.error, error_code=sol.code,
            settled=sol.settled,
            result={"admission": sol.admission.reason} if sol.admission else None,
            search=sol.search, finished_at=time.time(), lease_until=None))
        if done != 1:
            s.rollback()
            return False
        record_finished(s.connection(), job, sol)
        for task_id in sorted(effects.hits):
            out = increment_entry(s, job.tenant, task_id)
            if out is not None:
                bumps.append((task_id, *out))
        aged = count_hits(s, job.tenant, job.family, len(bumps), ctx.settings.lfu_aging_hits)
        for task in effects.added:
            insert_entry(s, task, plan_id, job.tenant, job_id=job.id)
        if effects.removed:
            s.execute(delete(CacheEntryRow).where(store.mine, CacheEntryRow.id.in_(effects.removed)))
    for b in bumps:
        store.bumped(*b)
    if aged:
        store.aged(job.family)
    for task in effects.added:
        store.publish(task)
    for task_id in effects.removed:
        store.forget(job.family, task_id)
    return True


def credit_global(ctx: WorkerContext, job: JobRow, spec: TaskSpec, own: set[str]) -> None:
    """The asynchronous global search of a miss: run once the task's answer is committed, so it never delays it."""
    store = ctx.store.scoped(job.tenant)
    credited = ctx.engine.credit_global(JobEffects(store), spec, own)
    if credited is None:
        return
    with ctx.sessions.begin() as s:
        out = increment_entry(s, job.tenant, credited)
        s.execute(update(JobRow).where(JobRow.id == job.id).values(credited_task=credited))
        aged = out is not None and count_hits(s, job.tenant, job.family, 1, ctx.settings.lfu_aging_hits)
        record_credit(s.connection(), job.tenant, job.family)
    if out is not None:
        store.bumped(credited, *out)
    if aged:
        store.aged(job.family)


def deadline(job: JobRow) -> float | None:
    """When the task's allowed planning time, counted from its submission, runs out (epoch [s]); None: never."""
    allowed = (job.payload or {}).get("allowed_planning_time")
    return None if allowed is None else job.created_at + float(allowed)


def _task(ctx: WorkerContext, job: JobRow, attempt: int) -> str:
    spec = _spec(job)
    effects = JobEffects(ctx.store.scoped(job.tenant))
    sol = ctx.engine.solve(effects, spec, memoize=job.memoize, planner=job.planner, seed=job.seed,
                           search_cache=job.search_cache, admit_result=job.admit,
                           ablation=(job.payload or {}).get("ablation"), deadline=deadline(job))
    if not commit(ctx, job, attempt, spec, sol, effects):
        return "skipped"
    if sol.missed and job.admit:  # a read-only run changes no frequency
        try:
            credit_global(ctx, job, spec, {t.id for t in effects.added})
        except Exception:  # noqa: BLE001 (the answer is committed; a lost credit costs one hit of f)
            log.exception("global-table search after job %s failed", job.id)
    return "succeeded" if sol.success else "failed"


def _finish(ctx: WorkerContext, job: JobRow, attempt: int, result: dict) -> str:
    with ctx.sessions.begin() as s:
        done = changed(s, fenced(job.id, attempt).values(status="succeeded", result=result,
                                                         finished_at=time.time(), lease_until=None))
    return "succeeded" if done == 1 else "skipped"


def _validate(ctx: WorkerContext, job: JobRow, attempt: int) -> str:
    """The payload's plan checked on the job's scene; the verdict is the job's result."""
    cell = ctx.engine.cell(job.family)
    plan = plan_from_public(cell.family, job.given()["plan"]["steps"])
    verdict = (PlanVerdict(False, False, [plan]) if isinstance(plan, StepReason)
               else validate_plan(cell, _spec(job), plan))
    return _finish(ctx, job, attempt, verdict_public(verdict))


def _scenario(ctx: WorkerContext, job: JobRow, attempt: int) -> str:
    """A MeCoBench task of the payload's mode, made against the tenant's live cache; the task is the job's
    result."""
    payload = job.given()
    made = scenario(ctx.engine.cell(job.family), ctx.store.scoped(job.tenant), payload["mode"],
                    int(payload["seed"]), traces=ctx.engine.traces, sampler=payload.get("sampler", SAMPLERS[0]))
    raw = made.spec.to_dict()
    raw.pop("scene_seed", None)
    return _finish(ctx, job, attempt, {"task": raw, "similarity": made.to_dict()})


def _thumbnail(ctx: WorkerContext, job: JobRow, attempt: int) -> str:
    """A picture of a cache entry's scene for the dashboard (the service loads no MuJoCo to draw it)."""
    entry_id = job.given()["entry_id"]
    with ctx.sessions() as s:
        row = s.get(CacheEntryRow, entry_id)
    if row is not None:
        cell = ctx.engine.cell(row.family)
        cell.reset(TaskSpec.from_dict(row.spec))
        with ctx.sessions.begin() as s:
            thumbnails.save(s.connection(), entry_id, png_bytes(render(cell.twin, thumbnails.CAMERA,
                                                                       *thumbnails.SIZE)))
    return _finish(ctx, job, attempt, {"rendered": row is not None})


def _progress(ctx: WorkerContext, job: JobRow, attempt: int, result: dict) -> None:
    """A long job's result so far, for the CLI's progress bar (its last write is the finished result)."""
    with ctx.sessions.begin() as s:
        s.execute(fenced(job.id, attempt).values(result=result))


def _imported(ctx: WorkerContext, store: SqlStore, cell: Cell, raw: dict) -> CachedTask | str:
    """The entry as this service will cache it for the store's tenant, or why it is refused: its checksum, its
    family's grammar, an identical entry of the tenant already here, or its plan re-validated in this twin."""
    family = cell.family
    if raw.get("checksum") != digest(raw):
        return "checksum mismatch: the entry was changed after export"
    try:
        spec = family.stated(TaskSpec.from_dict(raw["spec"]))
    except (KeyError, TypeError, ValueError, MecoError) as e:
        return f"the spec does not read: {type(e).__name__}: {e}"
    if spec.family != family.name:
        return f"a {spec.family} task in a {family.name} export"
    plan = plan_from_public(family, raw["plan"]["steps"])
    if isinstance(plan, StepReason):
        return f"the plan does not read: {plan.text()}"
    for i, (step, marks) in enumerate(zip(plan.steps, raw.get("phases") or [], strict=False)):
        if step.trajectory is not None and marks:  # the public plan has no phases: the search needs them
            if any(m["end"] >= len(step.trajectory.t) for m in marks):
                return f"the plan does not read: step {i + 1}: a phase ends past the trajectory's end"
            step.trajectory.phases = [PhaseMark(m["end"], {a: tuple(g) for a, g in m["goals"].items()})
                                      for m in marks]
    task = replace(CachedTask.solved(family, spec, plan, cell.fingerprint), frequency=raw["frequency"],
                   pinned=raw["pinned"])
    same = store.exact_ids(family.name, task.exact_key)
    if same:
        return f"identical to cached entry {same[0]}"
    verdict = validate_plan(cell, spec, plan)
    if not verdict.ok:
        return f"the plan fails in this twin: {verdict.summary()}"
    with ctx.sessions() as s:
        taken = s.get(CacheEntryRow, raw["id"]) is not None  # by any tenant: ids are the table's key
    if not taken:
        task = replace(task, id=raw["id"])  # the exported id where it is free
    return task


def _import(ctx: WorkerContext, job: JobRow, attempt: int) -> str:
    """Each exported entry checked and, if it passes, added to the job's tenant with its frequency and pin (a
    pin past the family's k is dropped); progress is written as it goes, for the CLI's bar."""
    cell, store = ctx.engine.cell(job.family), ctx.store.scoped(job.tenant)
    entries = job.given()["entries"]
    imported, refused = [], []
    for n, raw in enumerate(entries, 1):
        out = _imported(ctx, store, cell, raw)
        if isinstance(out, str):
            refused.append({"id": raw.get("id", ""), "reason": out})
        else:
            store.add(replace(out, pinned=False))
            if out.pinned:
                try:
                    store.pin(out.id, True)
                except TooManyPins:
                    pass  # the family has k pinned entries already: this one competes by frequency
            imported.append(out.id)
        _progress(ctx, job, attempt, {"checked": n, "imported": imported, "refused": refused})
    return _finish(ctx, job, attempt, {"checked": len(entries), "imported": imported,
                                       "refused": refused})


def _revalidate(ctx: WorkerContext, job: JobRow, attempt: int) -> str:
    """Every stale entry of the tenant's family re-validated in this twin: kept and stamped if it passes, removed if
    not; progress is written as it goes, for the CLI's bar."""
    cell, store = ctx.engine.cell(job.family), ctx.store.scoped(job.tenant)
    stale = store.stale_ids(job.family, cell.fingerprint)
    kept, removed = [], []
    for n, task_id in enumerate(stale, 1):
        why = revalidate(store, cell, task_id)
        if why is None:
            kept.append(task_id)
        else:
            removed.append({"id": task_id, "reason": why})
        _progress(ctx, job, attempt, {"stale": len(stale), "checked": n, "kept": kept, "removed": removed})
    return _finish(ctx, job, attempt, {"stale": len(stale), "checked": len(stale), "kept": kept,
                                       "removed": removed})


KINDS = {"task": _task, "validate": _validate, "scenario": _scenario, "thumbnail": _thumbnail, "import": _import,
         "revalidate": _revalidate}


def fail(ctx: WorkerContext, job_id: str, attempt: int, error: str, code: ErrorCode) -> None:
    with ctx.sessions.begin() as s:
        s.execute(fenced(job_id, attempt).values(status="failed", error=error[:2000], error_code=code,
                                                 finished_at=time.time(), lease_until=None))


def error_code(e: Exception) -> ErrorCode:
    """The code a job that raised `e` fails with."""
    if isinstance(e, CodedError):
        return e.code
    if isinstance(e, UnknownName):
        return ErrorCode.INVALID_REQUEST
    return ErrorCode.LLM_UNAVAILABLE if isinstance(e, LLMError) else ErrorCode.INTERNAL_ERROR


def run_job(job_id: str, ctx: WorkerContext | None = None) -> str:
    """Execute one job to its end; returns what happened ("succeeded", "failed", "skipped")."""
    ctx = ctx or context()
    attempt = claim(ctx.sessions, job_id, ctx.settings.job_lease_s)
    if attempt is None:
        return "skipped"  # finished already, or another worker holds a live lease
    lease = Lease(ctx.sessions, job_id, attempt, ctx.settings.job_lease_s, time.time() + ctx.settings.job_time_limit_s)
    lease.start()
    try:
        with ctx.sessions() as s:
            job = s.get_one(JobRow, job_id)  # the row `claim` just took
        outcome = KINDS[job.kind](ctx, job, attempt)
    except Exception as e:
        if isinstance(e, LLMError | CodedError | NoScenario):  # the job's error: one line, traceback in debug
            log.warning("job %s failed: %s: %s", job_id, type(e).__name__, e)
            log.debug("job %s failed", job_id, exc_info=True)
        else:
            log.exception("job %s failed", job_id)
        fail(ctx, job_id, attempt, f"{type(e).__name__}: {e}", error_code(e))
        outcome = "failed"
    finally:
        lease.stopped.set()
    if outcome != "skipped":
        publish(ctx.redis, job_id)
    return outcome
