"""The cache as operators see it: statistics, entries, and removing an entry (admin). Each key sees its tenant's
cache; an operator's sees every tenant's, and its writes (export, import, revalidate) act on its own tenant."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Path, Query, Response

from service import crud
from service.deps import Admin, OptionalCaller, RuntimeDep, SessionDep, Viewer, reader
from service.families import families
from service.jobs import JobId, Wait, submit
from service.public import (
    CacheExport,
    CacheStats,
    EntriesPublic,
    EntryDetail,
    EntryPublic,
    ImportPublic,
    JobAccepted,
    Message,
    RevalidationPublic,
)
from service.schemas import FamilyName
from service.security import Caller
from service.stats import cache_stats
from worker.storage.models import CacheEntryRow
from worker.storage.sqlstore import TooManyPins

router = APIRouter(prefix="/v1/cache", tags=["cache"])
EntryId = Annotated[str, Path(min_length=1, max_length=64)]


def cached_ids(rt: RuntimeDep, session: SessionDep, caller: Caller, family: str | None) -> set[str]:
    """The ids in the cache tables (the top k of each family) of the tenants the caller sees."""
    names = [family] if family else sorted(families())
    return {i for tenant in crud.tenants_of(session, caller) for f in names
            for i in rt.store.scoped(tenant).cache_ids(f)}


@router.get("/stats", response_model=CacheStats)
def read_stats(rt: RuntimeDep, session: SessionDep, caller: OptionalCaller) -> CacheStats:
    """Per family: entries, k, global table, hits, misses, hit rate, LLM cost, planning time by source, of the
    key's tenant (an operator: of every tenant; no key: of the default tenant); the most used entries (their
    ids) only with a key: a cache's contents are a customer's cell layouts."""
    scope = reader(caller).scope
    return cache_stats(session, rt.k_of, entries=caller is not None, tenant=scope).model_copy(update={"tenant": scope})


@router.get("/entries", response_model=EntriesPublic)
def read_entries(rt: RuntimeDep, session: SessionDep, caller: Viewer, family: FamilyName | None = None,
                 limit: Annotated[int, Query(ge=1, le=500)] = 50,
                 offset: Annotated[int, Query(ge=0, le=10**9)] = 0) -> EntriesPublic:
    """The tenant's global table, most used first; `in_cache_table` marks the top k."""
    data, count = crud.list_entries(session=session, caller=caller, family=family, limit=limit, offset=offset,
                                    cached=cached_ids(rt, session, caller, family))
    return EntriesPublic(data=data, count=count)


def _entry(session: SessionDep, caller: Caller, entry_id: str) -> CacheEntryRow:
    row = crud.entry_row(session, entry_id, caller)
    if row is None:
        raise HTTPException(404, f"no cache entry {entry_id}")
    return row


@router.get("/entries/{entry_id}", response_model=EntryDetail, responses={404: {"model": Message}})
def read_entry(entry_id: EntryId, rt: RuntimeDep, session: SessionDep, caller: Viewer) -> EntryDetail:
    """One cached task with its plan (404 for another tenant's)."""
    row = _entry(session, caller, entry_id)
    out = crud.get_entry(session=session, entry_id=entry_id, caller=caller,
                         cached=set(rt.store.scoped(row.tenant).cache_ids(row.family)))
    if out is None:  # removed since _entry read it
        raise HTTPException(404, f"no cache entry {entry_id}")
    return out


def _pin(entry_id: str, rt: RuntimeDep, session: SessionDep, caller: Caller, pinned: bool) -> EntryPublic:
    store = rt.store.scoped(_entry(session, caller, entry_id).tenant)
    try:
        task = store.pin(entry_id, pinned)
    except TooManyPins as e:
        raise HTTPException(409, str(e)) from e
    if task is None:
        raise HTTPException(404, f"no cache entry {entry_id}")
    row = session.get_one(CacheEntryRow, entry_id)
    session.refresh(row)
    return crud.entry_public(row, set(store.cache_ids(row.family)))


@router.post("/entries/{entry_id}/pin", response_model=EntryPublic,
             responses={404: {"model": Message}, 409: {"model": Message}})
def pin_entry(entry_id: EntryId, rt: RuntimeDep, session: SessionDep, caller: Admin) -> EntryPublic:
    """Keep an entry an operator trusts in its family's cache table whatever its frequency (never evicted by
    LFU); at most k per family and tenant (409 beyond)."""
    return _pin(entry_id, rt, session, caller, True)


@router.post("/entries/{entry_id}/unpin", response_model=EntryPublic, responses={404: {"model": Message}})
def unpin_entry(entry_id: EntryId, rt: RuntimeDep, session: SessionDep, caller: Admin) -> EntryPublic:
    """Let a pinned entry compete by frequency again."""
    return _pin(entry_id, rt, session, caller, False)


@router.get("/export", response_model=CacheExport)
def export_cache(session: SessionDep, caller: Admin, family: FamilyName) -> CacheExport:
    """The tenant's entries of the family in the exchange format (versioned; each entry with its plan,
    frequency, pin and a checksum), for `POST /v1/cache/import` on another service."""
    return crud.export_cache(session=session, family=family, tenant=caller.tenant)


@router.post("/import", status_code=202, response_model=JobAccepted,
             responses={200: {"model": ImportPublic, "description": "finished within ?wait"}})
async def import_cache(body: CacheExport, rt: RuntimeDep, caller: Admin, wait: Wait = 0):  # noqa: ANN201
    """A job that checks every entry (its checksum, its plan re-validated in this service's twin) and adds the
    ones that pass to the key's tenant, with their frequency and pin; it reports what it refused and why."""
    if body.family not in families():
        raise HTTPException(422, f"family: {body.family} is not registered here")
    return await submit(rt, lambda s: crud.create_import(session=s, body=body, tenant=caller.tenant),
                        lambda s, i: crud.get_import(session=s, job_id=i, caller=caller), wait)


@router.get("/imports/{job_id}", response_model=ImportPublic, responses={404: {"model": Message}})
def read_import(job_id: JobId, session: SessionDep, caller: Admin) -> ImportPublic:
    """An import's progress and, once done, what it added and what it refused."""
    out = crud.get_import(session=session, job_id=job_id, caller=caller)
    if out is None:
        raise HTTPException(404, f"no import {job_id}")
    return out


@router.post("/revalidate", status_code=202, response_model=JobAccepted,
             responses={200: {"model": RevalidationPublic, "description": "finished within ?wait"}})
async def revalidate_cache(rt: RuntimeDep, caller: Admin, family: FamilyName, wait: Wait = 0):  # noqa: ANN201
    """A job that re-validates every stale entry of the tenant's family (validated by another twin) in the
    running one: the ones that pass are served again, the others leave the cache."""
    return await submit(rt, lambda s: crud.create_revalidation(session=s, family=family, tenant=caller.tenant),
                        lambda s, i: crud.get_revalidation(session=s, job_id=i, caller=caller), wait)


@router.get("/revalidations/{job_id}", response_model=RevalidationPublic, responses={404: {"model": Message}})
def read_revalidation(job_id: JobId, session: SessionDep, caller: Admin) -> RevalidationPublic:
    """A revalidation's progress and, once done, what it kept and removed."""
    out = crud.get_revalidation(session=session, job_id=job_id, caller=caller)
    if out is None:
        raise HTTPException(404, f"no revalidation {job_id}")
    return out


@router.delete("/entries/{entry_id}", status_code=204, responses={404: {"model": Message}})
def delete_entry(entry_id: EntryId, rt: RuntimeDep, session: SessionDep, caller: Admin) -> Response:
    """Remove a task from the global table (and so from the cache table)."""
    if not rt.store.scoped(_entry(session, caller, entry_id).tenant).delete(entry_id):
        raise HTTPException(404, f"no cache entry {entry_id}")
    return Response(status_code=204)
