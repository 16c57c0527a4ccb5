"""The cache as operators see it: statistics, entries, and removing an entry (admin)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, HTTPException, Path, Query, Response

from service import crud
from service.deps import OptionalRole, RuntimeDep, SessionDep, require_admin, require_viewer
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
from service.stats import cache_stats
from worker.storage.models import CacheEntryRow
from worker.storage.sqlstore import TooManyPins

router = APIRouter(prefix="/v1/cache", tags=["cache"])
EntryId = Annotated[str, Path(min_length=1, max_length=64)]


def cached_ids(rt: RuntimeDep, family: str | None) -> set[str]:
    return {i for f in ([family] if family else sorted(families())) for i in rt.store.cache_ids(f)}


@router.get("/stats", response_model=CacheStats)
def read_stats(rt: RuntimeDep, session: SessionDep, role: OptionalRole) -> CacheStats:
    """Per family: entries, k, global table, hits, misses, hit rate, LLM cost, planning time by source; the most
    used entries (their ids) only with a key: a cache's contents are a customer's cell layouts."""
    return cache_stats(session, rt.k_of, entries=role is not None)


@router.get("/entries", response_model=EntriesPublic, dependencies=[Depends(require_viewer)])
def read_entries(rt: RuntimeDep, session: SessionDep, family: FamilyName | None = None,
                 limit: Annotated[int, Query(ge=1, le=500)] = 50,
                 offset: Annotated[int, Query(ge=0, le=10**9)] = 0) -> EntriesPublic:
    """The global table, most used first; `in_cache_table` marks the top k."""
    data, count = crud.list_entries(session=session, family=family, limit=limit, offset=offset,
                                    cached=cached_ids(rt, family))
    return EntriesPublic(data=data, count=count)


@router.get("/entries/{entry_id}", response_model=EntryDetail, dependencies=[Depends(require_viewer)],
            responses={404: {"model": Message}})
def read_entry(entry_id: EntryId, rt: RuntimeDep, session: SessionDep) -> EntryDetail:
    """One cached task with its plan."""
    out = crud.get_entry(session=session, entry_id=entry_id, cached=cached_ids(rt, None))
    if out is None:
        raise HTTPException(404, f"no cache entry {entry_id}")
    return out


def _pin(entry_id: str, rt: RuntimeDep, session: SessionDep, pinned: bool) -> EntryPublic:
    try:
        task = rt.store.pin(entry_id, pinned)
    except TooManyPins as e:
        raise HTTPException(409, str(e)) from e
    if task is None:
        raise HTTPException(404, f"no cache entry {entry_id}")
    row = session.get(CacheEntryRow, entry_id)
    session.refresh(row)
    return crud.entry_public(row, cached_ids(rt, row.family))


@router.post("/entries/{entry_id}/pin", response_model=EntryPublic, dependencies=[Depends(require_admin)],
             responses={404: {"model": Message}, 409: {"model": Message}})
def pin_entry(entry_id: EntryId, rt: RuntimeDep, session: SessionDep) -> EntryPublic:
    """Keep an entry an operator trusts in its family's cache table whatever its frequency (never evicted by
    LFU); at most k per family (409 beyond)."""
    return _pin(entry_id, rt, session, True)


@router.post("/entries/{entry_id}/unpin", response_model=EntryPublic, dependencies=[Depends(require_admin)],
             responses={404: {"model": Message}})
def unpin_entry(entry_id: EntryId, rt: RuntimeDep, session: SessionDep) -> EntryPublic:
    """Let a pinned entry compete by frequency again."""
    return _pin(entry_id, rt, session, False)


def _read_import(session, job_id: str) -> ImportPublic | None:  # noqa: ANN001
    return crud.get_import(session=session, job_id=job_id)


@router.get("/export", response_model=CacheExport, dependencies=[Depends(require_admin)])
def export_cache(session: SessionDep, family: FamilyName) -> CacheExport:
    """The family's entries in the exchange format (versioned; each entry with its plan, frequency, pin and a
    checksum), for `POST /v1/cache/import` on another service."""
    return crud.export_cache(session=session, family=family)


@router.post("/import", status_code=202, response_model=JobAccepted, dependencies=[Depends(require_admin)],
             responses={200: {"model": ImportPublic, "description": "finished within ?wait"}})
async def import_cache(body: CacheExport, rt: RuntimeDep, wait: Wait = 0):  # noqa: ANN201
    """A job that checks every entry (its checksum, its plan re-validated in this service's twin) and adds the
    ones that pass, with their frequency and pin; it reports what it refused and why."""
    if body.family not in families():
        raise HTTPException(422, f"family: {body.family} is not registered here")
    return await submit(rt, lambda s: crud.create_import(session=s, body=body), _read_import, wait)


@router.get("/imports/{job_id}", response_model=ImportPublic, dependencies=[Depends(require_admin)],
            responses={404: {"model": Message}})
def read_import(job_id: JobId, session: SessionDep) -> ImportPublic:
    """An import's progress and, once done, what it added and what it refused."""
    out = crud.get_import(session=session, job_id=job_id)
    if out is None:
        raise HTTPException(404, f"no import {job_id}")
    return out


def _read_revalidation(session, job_id: str) -> RevalidationPublic | None:  # noqa: ANN001
    return crud.get_revalidation(session=session, job_id=job_id)


@router.post("/revalidate", status_code=202, response_model=JobAccepted, dependencies=[Depends(require_admin)],
             responses={200: {"model": RevalidationPublic, "description": "finished within ?wait"}})
async def revalidate_cache(rt: RuntimeDep, family: FamilyName, wait: Wait = 0):  # noqa: ANN201
    """A job that re-validates every stale entry of the family (validated by another twin) in the running one:
    the ones that pass are served again, the others leave the cache."""
    return await submit(rt, lambda s: crud.create_revalidation(session=s, family=family), _read_revalidation, wait)


@router.get("/revalidations/{job_id}", response_model=RevalidationPublic, dependencies=[Depends(require_admin)],
            responses={404: {"model": Message}})
def read_revalidation(job_id: JobId, session: SessionDep) -> RevalidationPublic:
    """A revalidation's progress and, once done, what it kept and removed."""
    out = crud.get_revalidation(session=session, job_id=job_id)
    if out is None:
        raise HTTPException(404, f"no revalidation {job_id}")
    return out


@router.delete("/entries/{entry_id}", status_code=204, dependencies=[Depends(require_admin)],
               responses={404: {"model": Message}})
def delete_entry(entry_id: EntryId, rt: RuntimeDep) -> Response:
    """Remove a task from the global table (and so from the cache table)."""
    if not rt.store.delete(entry_id):
        raise HTTPException(404, f"no cache entry {entry_id}")
    return Response(status_code=204)
