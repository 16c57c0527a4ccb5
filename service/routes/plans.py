"""Plan validation: a controller checks that a plan (a cached one, or its own) still fits the scene in front of
it. The twin runs in a worker, so a validation is a job like a task: ?wait=S, or poll its id."""

from __future__ import annotations

from fastapi import APIRouter, Depends, HTTPException

from service import crud
from service.deps import RuntimeDep, SessionDep, Submitter, require_submit
from service.jobs import JobId, Wait, submit
from service.public import JobAccepted, Message, ValidationPublic
from service.schemas import ValidationCreate

router = APIRouter(prefix="/v1/plans", tags=["plans"], dependencies=[Depends(require_submit)])


@router.post("/validate", status_code=202, response_model=JobAccepted,
             responses={200: {"model": ValidationPublic, "description": "finished within ?wait"},
                        404: {"model": Message}, 422: {"model": Message}})
async def validate_plan(body: ValidationCreate, rt: RuntimeDep, caller: Submitter, wait: Wait = 0):
    """Check a plan exactly as given (or a finished task's plan) on a scene: start states, joint limits, dense
    collisions, grasps at their objects, objects nobody handles left in place, the family's rules and success."""
    try:
        return await submit(rt, lambda s: crud.create_validation(session=s, body=body, caller=caller),
                            lambda s, i: crud.get_validation(session=s, job_id=i, caller=caller), wait)
    except crud.NoPlan as e:
        raise HTTPException(404 if "no task" in str(e) else 422, str(e)) from None


@router.get("/validations/{job_id}", response_model=ValidationPublic, responses={404: {"model": Message}})
def read_validation(job_id: JobId, session: SessionDep, caller: Submitter) -> ValidationPublic:
    """The verdict of a validation once a worker has run it."""
    out = crud.get_validation(session=session, job_id=job_id, caller=caller)
    if out is None:
        raise HTTPException(404, f"no validation {job_id}")
    return out
