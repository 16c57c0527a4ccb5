"""Tasks: a controller submits one and reads back its validated plan."""

from __future__ import annotations

from typing import Annotated, Literal

from fastapi import APIRouter, Depends, HTTPException, Query
from fastapi.responses import Response

from service import crud
from service.deps import RuntimeDep, SessionDep, Submitter, require_submit
from service.families import families
from service.jobs import JobId, Wait, submit
from service.public import JobAccepted, Message, TaskPublic, TrajectoriesPublic
from service.schemas import TaskCreate
from service.trajectories import joint_trajectories

router = APIRouter(prefix="/v1/tasks", tags=["tasks"], dependencies=[Depends(require_submit)])


@router.post("", status_code=202, response_model=JobAccepted,
             responses={200: {"model": TaskPublic, "description": "finished within ?wait"}})
async def submit_task(task: TaskCreate, rt: RuntimeDep, caller: Submitter, wait: Wait = 0):
    """Queue a task in the key's tenant (its cache is the tenant's); with ?wait=S answer 200 with the finished
    task if it is done within S seconds."""
    return await submit(rt, lambda s: crud.create_job(session=s, task=task, tenant=caller.tenant),
                        lambda s, i: crud.task_json(session=s, job_id=i, caller=caller), wait)


@router.get("/{job_id}", response_model=TaskPublic, responses={404: {"model": Message}})
def read_task(job_id: JobId, session: SessionDep, caller: Submitter) -> Response:
    """The task's status and, once finished, its plan, source, reference and metrics (404 for another tenant's)."""
    out = crud.task_json(session=session, job_id=job_id, caller=caller)
    if out is None:
        raise HTTPException(404, f"no task {job_id}")
    return Response(out[1], media_type="application/json")


@router.get("/{job_id}/trajectories", response_model=TrajectoriesPublic,
            responses={404: {"model": Message}, 409: {"model": Message}})
def read_trajectories(job_id: JobId, session: SessionDep, caller: Submitter,
                      format: Annotated[Literal["joint_trajectory"], Query(
                          description="joint_trajectory: trajectory_msgs/JointTrajectory per robot and step")]
                      = "joint_trajectory",
                      partial: Annotated[bool, Query(description="a failed task's steps that ran before it failed "
                                                     "(they do not complete the task): to look at, not to run")]
                      = False) -> TrajectoriesPublic:
    """The task's plan per robot and step, with its controller's joint names, velocities, accelerations and
    grasp times: what a ROS 2 joint trajectory controller takes. Only a succeeded task's plan (409 before that),
    or with `partial` a failed one's executed steps."""
    task = crud.get_task(session=session, job_id=job_id, caller=caller)
    if task is None:
        raise HTTPException(404, f"no task {job_id}")
    plan = task.plan
    failed_steps = partial and task.status == "failed" and plan is not None and bool(plan.steps)
    if plan is None or (task.status != "succeeded" and not failed_steps):
        raise HTTPException(409, f"task {job_id} has not succeeded ({task.status}"
                                 f"{': ' + task.error.message[:300] if task.error else ''}): no plan to follow")
    return joint_trajectories(task.id, plan, families()[task.family].controller_joints)
