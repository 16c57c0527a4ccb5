"""MeCoBench scenarios generated against the live cache (the benchmark client uses them). Making one runs the
twin (physics, similarity), so it is a job like a task: ?wait=S, or poll its id."""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException

from service import crud
from service.deps import RuntimeDep, SessionDep, Submitter, require_submit
from service.jobs import JobId, Wait, submit
from service.public import JobAccepted, Message, ScenarioPublic
from service.schemas import ScenarioCreate

router = APIRouter(prefix="/v1/scenarios", tags=["scenarios"], dependencies=[Depends(require_submit)])


@router.post("", status_code=202, response_model=JobAccepted,
             responses={200: {"model": ScenarioPublic, "description": "made within ?wait"}})
async def make_scenario(body: ScenarioCreate, rt: RuntimeDep, caller: Submitter, wait: Wait = 0):
    """A random, similar (to a task in the tenant's cache) or dissimilar (to every one) task, ready to submit."""
    return await submit(rt, lambda s: crud.create_scenario(session=s, body=body, tenant=caller.tenant),
                        lambda s, i: crud.get_scenario(session=s, job_id=i, caller=caller), wait)


@router.get("/{job_id}", response_model=ScenarioPublic, responses={404: {"model": Message}})
def read_scenario(job_id: JobId, session: SessionDep, caller: Submitter) -> ScenarioPublic:
    """The scenario's task once a worker has made it."""
    out = crud.get_scenario(session=session, job_id=job_id, caller=caller)
    if out is None:
        raise HTTPException(404, f"no scenario {job_id}")
    return out
