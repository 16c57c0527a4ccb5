"""Storage functions the routes call: jobs in, tasks and cache entries out as their public schemas."""

from __future__ import annotations

import threading
import time
import uuid
from collections import OrderedDict
from typing import Any, cast

from sqlalchemy import func, select
from sqlalchemy.orm import Session

from service.public import (
    CacheExport,
    EntryDetail,
    EntryPublic,
    ErrorPublic,
    ExportedEntry,
    ImportPublic,
    LegacySource,
    MetricsPublic,
    PlanPublic,
    RevalidationPublic,
    ScenarioPublic,
    ScenarioSimilarity,
    SearchPublic,
    TaskPublic,
    TaskSpecPublic,
    ValidationPublic,
)
from service.schemas import ScenarioCreate, TaskCreate, ValidationCreate
from service.security import Caller
from sim.errors import MecoError
from sim.plan import public_step
from sim.task import SAMPLERS
from worker.storage.exchange import digest
from worker.storage.models import CacheEntryRow, JobRow, PlanRow
from worker.storage.tallies import record_created


def create_job(*, session: Session, task: TaskCreate, tenant: str) -> JobRow:
    job = JobRow(id=uuid.uuid4().hex, tenant=tenant, family=task.family, spec=task.spec_dict(), planner=task.planner,
                 memoize=task.memoize, search_cache=task.search_cache, admit=task.admit, seed=task.seed,
                 status="queued", attempt=0, created_at=time.time(),
                 payload={k: v for k, v in (("ablation", task.ablation),
                                            ("allowed_planning_time", task.allowed_planning_time)) if v} or None)
    session.add(job)
    record_created(session.connection(), tenant, task.family)
    return job


def _job(session: Session, job_id: str, kind: str, caller: Caller) -> JobRow | None:
    """The job of that id and kind if the caller may see it (its tenant's, or any for an operator): another
    tenant's job is as absent as one that never was."""
    job = session.get(JobRow, job_id)
    return job if job is not None and job.kind == kind and caller.sees(job.tenant) else None


class NoPlan(MecoError, LookupError):
    """A validation names a task that does not exist or has no plan."""


def create_validation(*, session: Session, body: ValidationCreate, caller: Caller) -> JobRow:
    """A validation job: the scene as a task's, the plan as GET /v1/tasks/{id} gives it (copied from the task)."""
    if body.task_id is not None:
        task = _job(session, body.task_id, "task", caller)
        if task is None:
            raise NoPlan(f"task_id: no task {body.task_id}")
        plan = session.get(PlanRow, task.plan_id) if task.plan_id else None
        if plan is None or not plan.steps:
            raise NoPlan(f"task_id: task {body.task_id} has no plan (status {task.status})")
        steps = plan_public(plan.steps).model_dump(mode="json")
    elif body.plan is not None:
        steps = body.plan.model_dump(mode="json")
    else:  # what ValidationCreate's own check refuses
        raise ValueError("give exactly one of plan and task_id")
    return queued(session, "validate", caller.tenant, body.family, body.spec_dict(),
                   {"plan": steps, "task_id": body.task_id})


def queued(session: Session, kind: str, tenant: str, family: str, spec: dict[str, Any] | None = None,
            payload: dict[str, Any] | None = None, seed: int = 0) -> JobRow:
    """A queued job of the tenant that is not a task (a validation, scenario, import, revalidation, picture):
    nothing planned, cached or admitted."""
    job = JobRow(id=uuid.uuid4().hex, tenant=tenant, kind=kind, family=family, spec=spec or {"family": family},
                 planner="", memoize=False, search_cache=False, admit=False, seed=seed, status="queued", attempt=0,
                 created_at=time.time(), payload=payload)
    session.add(job)
    return job


def create_scenario(*, session: Session, body: ScenarioCreate, tenant: str) -> JobRow:
    payload = {"mode": body.mode, "seed": body.seed, "sampler": body.sampler}
    return queued(session, "scenario", tenant, body.family, payload=payload, seed=body.seed)


def get_scenario(*, session: Session, job_id: str, caller: Caller) -> ScenarioPublic | None:
    job = _job(session, job_id, "scenario", caller)
    if job is None:
        return None
    task, sim = (job.result or {}).get("task"), (job.result or {}).get("similarity")
    payload = job.given()
    return ScenarioPublic(id=job.id, status=job.status, family=job.family, mode=payload["mode"], seed=job.seed,
                          sampler=payload.get("sampler", SAMPLERS[0]),
                          task=TaskSpecPublic.model_validate(task) if task else None,
                          similarity=ScenarioSimilarity.model_validate(sim) if sim else None,
                          error=ErrorPublic.of(job.error, job.error_code),
                          created_at=job.created_at, finished_at=job.finished_at)


def validation_public(job: JobRow) -> ValidationPublic:
    out = job.result or {}
    return ValidationPublic(id=job.id, status=job.status, family=job.family, spec=job.spec, valid=out.get("valid"),
                            success=out.get("success"), steps_checked=out.get("steps_checked"),
                            reasons=out.get("reasons", []), unmet=out.get("unmet", []),
                            sim_time_s=out.get("sim_time_s"),
                            error=ErrorPublic.of(job.error, job.error_code),
                            created_at=job.created_at, finished_at=job.finished_at)


def get_validation(*, session: Session, job_id: str, caller: Caller) -> ValidationPublic | None:
    job = _job(session, job_id, "validate", caller)
    return None if job is None else validation_public(job)


def plan_public(steps: list[dict[str, Any]]) -> PlanPublic:
    return PlanPublic.model_validate({"steps": [public_step(st) for st in steps]})


PLANS_KEPT = 32  # encoded public plans a service process keeps (a few hundred kB each)
_plans: OrderedDict[str, bytes] = OrderedDict()
_plans_lock = threading.Lock()


def plan_json(*, session: Session, plan_id: str) -> bytes:
    """A plan row's public form as JSON, encoded once per process: plan rows never change, and reading,
    decoding and encoding a plan is most of what answering a cache hit costs."""
    with _plans_lock:
        if (body := _plans.get(plan_id)) is not None:
            _plans.move_to_end(plan_id)
            return body
    body = plan_public(session.get_one(PlanRow, plan_id).steps).model_dump_json().encode()
    with _plans_lock:
        _plans[plan_id] = body
        while len(_plans) > PLANS_KEPT:
            _plans.popitem(last=False)
    return body


def task_json(*, session: Session, job_id: str, caller: Caller) -> tuple[str, bytes] | None:
    """A task's status and public form as JSON, its plan from plan_json: what ?wait and GET answer."""
    job = _job(session, job_id, "task", caller)
    if job is None:
        return None
    head = task_public(session=session, job=job, with_plan=False)
    if job.plan_id is None:
        return job.status, head.model_dump_json().encode()
    return job.status, (head.model_dump_json(exclude={"plan"}).encode()[:-1] + b',"plan":'
                        + plan_json(session=session, plan_id=job.plan_id) + b"}")


def task_public(*, session: Session, job: JobRow, with_plan: bool = True) -> TaskPublic:
    plan = session.get(PlanRow, job.plan_id) if job.plan_id and with_plan else None
    legacy = "cache" if job.source == "identical" or (
        job.source == "s_planner" and job.metrics and not job.metrics.get("replanned_phases", 1)) else job.source
    return TaskPublic(id=job.id, status=job.status, tenant=job.tenant, family=job.family, planner=job.planner,
                      memoize=job.memoize, search_cache=job.search_cache, admit=job.admit,
                      ablation=(job.payload or {}).get("ablation"),
                      spec=job.spec, source=job.source, legacy_source=cast(LegacySource | None, legacy),
                      settled=job.settled or {}, reference_task=job.reference_task,
                      similarity=job.similarity, admitted=job.admitted,
                      admission=(job.result or {}).get("admission"), seed=job.seed,
                      plan=plan_public(plan.steps) if plan else None,
                      metrics=None if job.metrics is None else MetricsPublic.model_validate(job.metrics),
                      search=None if job.search is None else SearchPublic.model_validate(job.search),
                      error=ErrorPublic.of(job.error, job.error_code),
                      attempt=job.attempt, created_at=job.created_at, finished_at=job.finished_at)


def get_task(*, session: Session, job_id: str, caller: Caller) -> TaskPublic | None:
    job = _job(session, job_id, "task", caller)
    return None if job is None else task_public(session=session, job=job)


def entry_public(row: CacheEntryRow, cached: set[str]) -> EntryPublic:
    return EntryPublic(id=row.id, tenant=row.tenant, family=row.family, signature=row.signature, steps=row.steps,
                       frequency=row.frequency, created_at=row.created_at, last_used_at=row.last_used_at,
                       job_id=row.job_id, in_cache_table=row.id in cached, pinned=bool(row.pinned), spec=row.spec)


def list_entries(*, session: Session, caller: Caller, family: str | None, limit: int, offset: int,
                 cached: set[str]) -> tuple[list[EntryPublic], int]:
    q = select(CacheEntryRow)
    n = select(func.count()).select_from(CacheEntryRow)
    if caller.scope is not None:
        q, n = q.where(CacheEntryRow.tenant == caller.scope), n.where(CacheEntryRow.tenant == caller.scope)
    if family:
        q, n = q.where(CacheEntryRow.family == family), n.where(CacheEntryRow.family == family)
    rows = session.execute(q.order_by(CacheEntryRow.frequency.desc(), CacheEntryRow.id).offset(offset)
                           .limit(limit)).scalars()
    return [entry_public(r, cached) for r in rows], session.execute(n).scalar_one()


def tenants_of(session: Session, caller: Caller) -> list[str]:
    """The tenants whose cache the caller reads: its own, or (an operator) every one that has entries."""
    if caller.scope is not None:
        return [caller.scope]
    return sorted(session.execute(select(CacheEntryRow.tenant).distinct()).scalars())


def entry_row(session: Session, entry_id: str, caller: Caller) -> CacheEntryRow | None:
    """The entry if the caller may see it (another tenant's is as absent as one that never was)."""
    row = session.get(CacheEntryRow, entry_id)
    return row if row is not None and caller.sees(row.tenant) else None


def get_entry(*, session: Session, entry_id: str, caller: Caller, cached: set[str]) -> EntryDetail | None:
    row = entry_row(session, entry_id, caller)
    if row is None:
        return None
    plan = session.get_one(PlanRow, row.plan_id)
    return EntryDetail(**entry_public(row, cached).model_dump(), plan=plan_public(plan.steps))


def export_cache(*, session: Session, family: str, tenant: str) -> CacheExport:
    """Every entry of the tenant's family's global table, most used first, each with its checksum."""
    rows = session.execute(select(CacheEntryRow, PlanRow).join(PlanRow, PlanRow.id == CacheEntryRow.plan_id)
                           .where(CacheEntryRow.tenant == tenant, CacheEntryRow.family == family)
                           .order_by(CacheEntryRow.frequency.desc(), CacheEntryRow.id)).all()
    entries = []
    for row, plan in rows:
        phases = [(st.get("trajectory") or {}).get("phases", []) for st in plan.steps]
        raw = ExportedEntry(id=row.id, spec=row.spec, plan=plan_public(plan.steps), phases=phases,
                            frequency=row.frequency, pinned=bool(row.pinned), checksum="").model_dump(mode="json")
        entries.append(ExportedEntry.model_validate({**raw, "checksum": digest(raw)}))
    return CacheExport(family=family, exported_at=time.time(), entries=entries)


def create_import(*, session: Session, body: CacheExport, tenant: str) -> JobRow:
    """An import job: the worker checks every entry and adds the ones that pass to the tenant's cache."""
    return queued(session, "import", tenant, body.family, payload={"entries": [e.model_dump(mode="json")
                                                                         for e in body.entries]})


def get_import(*, session: Session, job_id: str, caller: Caller) -> ImportPublic | None:
    job = _job(session, job_id, "import", caller)
    if job is None:
        return None
    out = job.result or {}
    return ImportPublic(id=job.id, status=job.status, family=job.family, entries=len(job.given()["entries"]),
                        checked=out.get("checked", 0), imported=out.get("imported", []),
                        refused=out.get("refused", []), error=ErrorPublic.of(job.error, job.error_code),
                        created_at=job.created_at, finished_at=job.finished_at)


def create_revalidation(*, session: Session, family: str, tenant: str) -> JobRow:
    return queued(session, "revalidate", tenant, family)


def get_revalidation(*, session: Session, job_id: str, caller: Caller) -> RevalidationPublic | None:
    job = _job(session, job_id, "revalidate", caller)
    if job is None:
        return None
    out = job.result or {}
    return RevalidationPublic(id=job.id, status=job.status, family=job.family, stale=out.get("stale", 0),
                              checked=out.get("checked", 0), kept=out.get("kept", []),
                              removed=out.get("removed", []), error=ErrorPublic.of(job.error, job.error_code),
                              created_at=job.created_at, finished_at=job.finished_at)
