"""The sweeper: a thread of the service that puts back jobs whose worker died (their lease ran out, or their
pool process died) or whose queue message was lost (Redis came back empty, a pool replaced), and gives up on a
job after MAX_ATTEMPTS."""

from __future__ import annotations

import logging
import threading
import time

from sqlalchemy import select, update
from sqlalchemy.orm import Session, sessionmaker

from sim.errors import ErrorCode
from worker.jobs.dispatch import GAVE_UP, MAX_ATTEMPTS, Dispatcher
from worker.storage.models import JobRow

log = logging.getLogger(__name__)


def sweep(sm: sessionmaker[Session], dispatcher: Dispatcher) -> int:
    """One pass; returns how many jobs were sent again."""
    now = time.time()
    with sm.begin() as s:
        dead = s.execute(select(JobRow.id, JobRow.attempt).where(JobRow.status == "running",
                                                                 JobRow.lease_until < now)).all()
        give_up = [i for i, a in dead if a >= MAX_ATTEMPTS]
        again = [i for i, a in dead if a < MAX_ATTEMPTS]
        if give_up:
            s.execute(update(JobRow).where(JobRow.id.in_(give_up), JobRow.status == "running",
                                           JobRow.lease_until < now)
                      .values(status="failed", finished_at=now, lease_until=None, error=GAVE_UP,
                              error_code=ErrorCode.WORKER_LOST))
        if again:
            s.execute(update(JobRow).where(JobRow.id.in_(again), JobRow.status == "running", JobRow.lease_until < now)
                      .values(status="queued", lease_until=None))
    unsent = sorted(dispatcher.unsent)
    dispatcher.unsent.difference_update(unsent)  # not clear(): a request thread may add one meanwhile
    resend = list(dict.fromkeys(again + dispatcher.reclaim(sm) + unsent))
    sent = _send(dispatcher, resend)
    with sm() as s:
        queued = list(s.execute(select(JobRow.id).where(JobRow.status == "queued")).scalars())
    try:
        lost = dispatcher.lost(queued)
    except Exception as e:  # noqa: BLE001 (the broker is down: try again next pass)
        log.warning("sweeper: broker unreachable: %s", e)
        lost = []
    sent_now = set(resend)
    lost = [j for j in lost if j not in sent_now]
    sent += _send(dispatcher, lost)
    if resend:
        log.info("sweeper: resent %d jobs (leases ran out, workers died or the broker was down)", len(resend))
    if lost:
        log.info("sweeper: resent %d queued jobs that had no message (queue lost)", len(lost))
    return sent


def _send(dispatcher: Dispatcher, job_ids: list[str]) -> int:
    sent = 0
    for job_id in job_ids:
        try:
            dispatcher.submit(job_id)
            sent += 1
        except Exception as e:  # noqa: BLE001
            dispatcher.unsent.add(job_id)
            log.warning("sweeper: could not resend %s: %s", job_id, e)
    return sent


class Sweeper(threading.Thread):
    def __init__(self, sm: sessionmaker[Session], dispatcher: Dispatcher, interval_s: float) -> None:
        super().__init__(daemon=True, name="meco-sweeper")
        self.sm, self.dispatcher, self.interval_s = sm, dispatcher, interval_s
        self.stopped = threading.Event()

    def run(self) -> None:
        wake = self.dispatcher.wake
        while not self.stopped.is_set():
            wake.clear()
            try:
                sweep(self.sm, self.dispatcher)
            except Exception:  # noqa: BLE001 (the database may be restarting; the next pass retries)
                log.exception("sweeper pass failed")
            wake.wait(self.interval_s)
