"""How a route hands work to the workers: write the job row, send it, and answer 200 with the finished job if
it ends within ?wait seconds, else 202 with its id to poll. Tasks, validations and scenarios all go this way."""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import Callable
from typing import Annotated

from fastapi import Path, Query
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import JSONResponse, Response
from pydantic import BaseModel
from sqlalchemy.orm import Session

from service.public import (
    ImportPublic,
    JobAccepted,
    RevalidationPublic,
    ScenarioPublic,
    TaskPublic,
    ValidationPublic,
)
from service.runtime import Runtime
from worker.storage.models import JobRow

MAX_WAIT_S = 60.0
JobId = Annotated[str, Path(min_length=1, max_length=64)]
Wait = Annotated[float, Query(ge=0, le=MAX_WAIT_S, description="seconds to wait")]


JobPublic = TaskPublic | ValidationPublic | ScenarioPublic | ImportPublic | RevalidationPublic  # each with a status
Read = Callable[[Session, str], JobPublic | tuple[str, bytes] | None]


async def submit(rt: Runtime, make: Callable[[Session], JobRow], read: Read, wait: float) -> Response:
    """`make` adds the job row in a session; `read` gives the job's public form by id (a model, or its status
    and JSON already encoded). A waiting request is woken by the job's end notice and re-reads the row every
    `wait_poll_s` in case a notice was lost."""

    def create() -> str:
        with rt.sessions.begin() as s:
            return make(s).id

    def finished() -> bytes | None:
        with rt.sessions() as s:
            out = read(s, job_id)
        if isinstance(out, BaseModel):
            out = out.status, out.model_dump_json().encode()  # pydantic's own encoder: a plan is big
        return out[1] if out is not None and out[0] in ("succeeded", "failed") else None

    job_id = await run_in_threadpool(create)
    if wait <= 0:
        await run_in_threadpool(rt.dispatcher.offer, job_id)
        return _accepted(job_id)
    deadline = time.monotonic() + wait
    with rt.dispatcher.notices.waiting(job_id) as ended:  # before the job can end, so its end is not missed
        await run_in_threadpool(rt.dispatcher.offer, job_id)
        while True:
            ended.clear()  # before the read: a notice that comes after it wakes the wait below
            if (body := await run_in_threadpool(finished)) is not None:
                return Response(body, status_code=200, media_type="application/json")
            left = deadline - time.monotonic()
            if left <= 0:
                return _accepted(job_id)
            pause = min(left, rt.settings.wait_poll_s)
            if rt.settings.wait_notify:
                with contextlib.suppress(TimeoutError):
                    await asyncio.wait_for(ended.wait(), pause)
            else:
                await asyncio.sleep(pause)


def _accepted(job_id: str) -> JSONResponse:
    return JSONResponse(JobAccepted(id=job_id, status="queued").model_dump(), status_code=202)
