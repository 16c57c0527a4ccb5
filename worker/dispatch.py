"""Where jobs go once their row is written: a Celery queue on Redis, or (embedded default) a local process
pool. The sweeper puts back jobs whose worker died (lease ran out) or whose queue message was lost
(Redis came back empty), and gives up on a job after MAX_ATTEMPTS."""

from __future__ import annotations

import logging
import multiprocessing
import threading
import time
import uuid
from abc import ABC, abstractmethod
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from sqlalchemy import select, update
from sqlalchemy.orm import Session, sessionmaker

from worker.db.models import JobRow
from worker.settings import Settings

log = logging.getLogger(__name__)
MAX_ATTEMPTS = 3
BROKER_EPOCH = "meco:broker:epoch"  # absent after Redis restarts empty: the queue's messages are gone


class Dispatcher(ABC):
    unsent: set[str]  # jobs whose message could not be sent (broker down); the sweeper retries them

    @abstractmethod
    def submit(self, job_id: str) -> None: ...

    def offer(self, job_id: str) -> None:
        """Send a new job; if the broker is unreachable the row stays queued and the sweeper sends it later."""
        try:
            self.submit(job_id)
        except Exception as e:  # noqa: BLE001
            log.warning("could not enqueue %s (will retry): %s", job_id, e)
            self.unsent.add(job_id)

    @abstractmethod
    def workers_alive(self) -> bool: ...

    def queue_lost(self) -> bool:
        """True when queued messages may have been lost since the last call (then every queued job is resent)."""
        return False

    def close(self) -> None:  # noqa: B027 (most dispatchers hold nothing to close)
        """Stop taking jobs."""


_pool_ctx: Any = None


def _pool_init(settings_json: str) -> None:
    global _pool_ctx
    from worker.jobs import build_context

    _pool_ctx = build_context(Settings.model_validate_json(settings_json))


def _pool_run(job_id: str) -> str:
    from worker.jobs import run_job

    return run_job(job_id, _pool_ctx)


class LocalPool(Dispatcher):
    """The embedded default: worker processes (spawned, each keeps its MuJoCo models) fed by this process."""

    def __init__(self, settings: Settings) -> None:
        self.unsent = set()
        self.settings = settings
        self.pool = self._new_pool()
        self._first = True
        self._lock = threading.Lock()

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.settings.local_workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_pool_init, initargs=(self.settings.model_dump_json(),))

    def submit(self, job_id: str) -> None:
        """A pool broken by a killed worker process is replaced; its lost jobs come back through the sweeper."""
        with self._lock:
            if getattr(self.pool, "_broken", False):
                log.warning("a local worker process died; starting a new pool")
                self.pool.shutdown(wait=False, cancel_futures=True)
                self.pool = self._new_pool()
            self.pool.submit(_pool_run, job_id).add_done_callback(self._log_crash)

    @staticmethod
    def _log_crash(fut: Any) -> None:
        if fut.exception() is not None:
            log.error("local worker crashed: %s", fut.exception())

    def workers_alive(self) -> bool:
        """The pool takes jobs (a broken one is replaced on the next submit)."""
        return not getattr(self.pool, "_shutdown_thread", False)

    def queue_lost(self) -> bool:
        """The pool's queue lives in this process: jobs queued by an earlier process are resent once."""
        first, self._first = self._first, False
        return first

    def close(self) -> None:
        self.pool.shutdown(wait=False, cancel_futures=True)


class CeleryDispatcher(Dispatcher):
    def __init__(self, settings: Settings) -> None:
        from worker.celery_app import JOB_TASK, make_app
        from worker.jobs import redis_client

        self.unsent = set()
        self.app = make_app(settings)
        self.task = JOB_TASK
        self.redis = redis_client(settings)

    def submit(self, job_id: str) -> None:
        self.app.send_task(self.task, args=[job_id])

    def workers_alive(self) -> bool:
        try:
            return bool(self.app.control.ping(timeout=1.0))
        except Exception:  # noqa: BLE001 (a broker outage means no worker is reachable)
            return False

    def queue_lost(self) -> bool:
        return bool(self.redis.set(BROKER_EPOCH, uuid.uuid4().hex, nx=True))


def make_dispatcher(settings: Settings) -> Dispatcher:
    return CeleryDispatcher(settings) if settings.redis_url else LocalPool(settings)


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
                      .values(status="failed", finished_at=now, lease_until=None,
                              error=f"gave up after {MAX_ATTEMPTS} attempts: the worker was lost or timed out"))
        if again:
            s.execute(update(JobRow).where(JobRow.id.in_(again), JobRow.status == "running", JobRow.lease_until < now)
                      .values(status="queued", lease_until=None))
    resend = list(again) + sorted(dispatcher.unsent)
    dispatcher.unsent.clear()
    try:
        lost = dispatcher.queue_lost()
    except Exception as e:  # noqa: BLE001 (the broker is down: try again next pass)
        log.warning("sweeper: broker unreachable: %s", e)
        return 0
    if lost:
        with sm() as s:
            resend = list(s.execute(select(JobRow.id).where(JobRow.status == "queued")).scalars())
    for job_id in resend:
        try:
            dispatcher.submit(job_id)
        except Exception as e:  # noqa: BLE001
            dispatcher.unsent.add(job_id)
            log.warning("sweeper: could not resend %s: %s", job_id, e)
    if resend:
        log.info("sweeper: resent %d jobs (%s)", len(resend), "queue lost" if lost else "leases ran out")
    return len(resend)


class Sweeper(threading.Thread):
    def __init__(self, sm: sessionmaker[Session], dispatcher: Dispatcher, interval_s: float) -> None:
        super().__init__(daemon=True, name="meco-sweeper")
        self.sm, self.dispatcher, self.interval_s = sm, dispatcher, interval_s
        self.stopped = threading.Event()

    def run(self) -> None:
        while True:
            try:
                sweep(self.sm, self.dispatcher)
            except Exception:  # noqa: BLE001 (the database may be restarting; the next pass retries)
                log.exception("sweeper pass failed")
            if self.stopped.wait(self.interval_s):
                return
