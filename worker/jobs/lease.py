"""A job's claim on its row: taken with a lease that its worker keeps renewing, and writes fenced by the attempt
number, so a worker whose lease ran out (it died, or overran its time limit) can no longer write the job."""

from __future__ import annotations

import logging
import threading
import time
from typing import Any, cast

from sqlalchemy import CursorResult, Update, update
from sqlalchemy.orm import Session, sessionmaker

from worker.storage.models import JobRow

log = logging.getLogger(__name__)


def claim(sm: sessionmaker[Session], job_id: str, lease_s: float) -> int | None:
    """Take the job if it is queued or its last worker's lease ran out; returns this attempt's number."""
    now = time.time()
    with sm.begin() as s:
        free = (JobRow.status == "queued") | ((JobRow.status == "running") & (JobRow.lease_until < now))
        row = s.execute(update(JobRow).where(JobRow.id == job_id).where(free)
                        .values(status="running", attempt=JobRow.attempt + 1, lease_until=now + lease_s, started_at=now)
                        .returning(JobRow.attempt)).first()
    return None if row is None else int(row[0])


class Lease(threading.Thread):
    """Renews the job's lease every third of its length until stopped, but never past `deadline` (epoch seconds,
    like lease_until): a job that overruns its time limit, hung or busy, loses its lease and the sweeper takes it
    back instead of it being held for ever."""

    def __init__(self, sm: sessionmaker[Session], job_id: str, attempt: int, lease_s: float, deadline: float) -> None:
        super().__init__(daemon=True, name=f"lease-{job_id[:8]}")
        self.sm, self.job_id, self.attempt, self.lease_s, self.deadline = sm, job_id, attempt, lease_s, deadline
        self.stopped = threading.Event()

    def run(self) -> None:
        while not self.stopped.wait(self.lease_s / 3):
            now = time.time()
            if now >= self.deadline:
                log.warning("job %s is past its time limit: its lease is no longer renewed", self.job_id)
                return
            try:
                with self.sm.begin() as s:
                    s.execute(update(JobRow).where(JobRow.id == self.job_id, JobRow.attempt == self.attempt,
                                                   JobRow.status == "running")
                              .values(lease_until=min(now + self.lease_s, self.deadline)))
            except Exception as e:  # noqa: BLE001 (a missed renewal is retried; the job goes on)
                log.warning("lease renewal of %s failed: %s", self.job_id, e)


def fenced(job_id: str, attempt: int) -> Update:
    """An update of the job that only the attempt holding it may make."""
    return update(JobRow).where(JobRow.id == job_id, JobRow.attempt == attempt, JobRow.status == "running")


def changed(s: Session, stmt: Update) -> int:
    """How many rows the UPDATE changed (the Session types every result as a plain Result; an UPDATE's is a
    CursorResult, which has the count)."""
    return cast(CursorResult[Any], s.execute(stmt)).rowcount
