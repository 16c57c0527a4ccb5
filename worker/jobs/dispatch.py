"""Where jobs go once their row is written: a Celery queue on Redis, or (embedded default) a local process
pool. Both send a job by name: this module, which the service imports, never imports the engine; the pool's
processes load it (JOB_MODULE) and Celery's workers run the task named JOB_TASK (worker/jobs/celery_worker.py)."""

from __future__ import annotations

import functools
import importlib
import logging
import multiprocessing
import os
import signal
import threading
import time
import uuid
from abc import ABC, abstractmethod
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from sqlalchemy import select, update
from sqlalchemy.orm import Session, sessionmaker

from sim.errors import ErrorCode
from worker.jobs.celery_app import JOB_TASK, make_app
from worker.jobs.lease import changed
from worker.jobs.notify import Notices
from worker.process import exit_with_parent
from worker.storage.models import JobRow
from worker.storage.session import redis_client
from worker.storage.settings import Settings

log = logging.getLogger(__name__)
MAX_ATTEMPTS = 3
GAVE_UP = f"gave up after {MAX_ATTEMPTS} attempts: the worker was lost or timed out"
BROKER_EPOCH = "meco:broker:epoch"  # absent after Redis restarts empty: the queue's messages are gone
JOB_MODULE = "worker.jobs.run"  # what a pool process loads to run jobs: its build_context and run_job


class Dispatcher(ABC):
    unsent: set[str]  # jobs whose message could not be sent (broker down); the sweeper retries them
    wake: threading.Event  # set to make the sweeper run its next pass now
    notices: Notices  # the requests waiting on a job (?wait), fired when it ends

    def __init__(self) -> None:
        self.unsent = set()
        self.wake = threading.Event()
        self.notices = Notices()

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

    def lost(self, queued: list[str]) -> list[str]:
        """Of these queued jobs, those with no live message (the sweeper sends them again)."""
        return []

    def reclaim(self, sm: sessionmaker[Session]) -> list[str]:
        """Jobs this dispatcher saw its worker lose, made queued again; the sweeper sends them again."""
        return []

    def close(self) -> None:
        """Stop taking jobs (and let the sweeper see that it was stopped)."""
        self.wake.set()


_pool_run_job: Any = None  # in a pool process: run_job bound to that process's context


def _pool_init(settings_json: str, parent: int) -> None:
    global _pool_run_job
    exit_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the service, which ends its pool: no tracebacks
    jobs = importlib.import_module(JOB_MODULE)
    _pool_run_job = functools.partial(jobs.run_job, ctx=jobs.build_context(Settings.model_validate_json(settings_json)))


def _pool_run(job_id: str) -> str:
    return _pool_run_job(job_id)


class LocalPool(Dispatcher):
    """The embedded default: worker processes (spawned, each keeps its MuJoCo models) fed by this process.
    A process that dies breaks the whole pool and fails every job sent to it: those come back through
    `reclaim`, and the pool is replaced on the next submit."""

    def __init__(self, settings: Settings) -> None:
        super().__init__()
        self.settings = settings
        self.pool = self._new_pool()
        self._closed = False
        self._lock = threading.Lock()  # the pool: replaced and fed by one thread at a time
        self._jobs_lock = threading.Lock()  # the two below; taken by the pool's thread too, never held long
        self._flight: dict[str, Future] = {}  # job -> its future in the current pool
        self._failed: dict[str, str] = {}  # job -> why its future failed, for the sweeper's next pass

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.settings.local_workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_pool_init, initargs=(self.settings.model_dump_json(), os.getpid()))

    def submit(self, job_id: str) -> None:
        with self._lock:
            if self._closed:
                raise RuntimeError("the local worker pool is closed")
            try:
                fut = self.pool.submit(_pool_run, job_id)
            except BrokenProcessPool:
                self._replace_pool()
                fut = self.pool.submit(_pool_run, job_id)
            with self._jobs_lock:
                self._flight[job_id] = fut
        fut.add_done_callback(functools.partial(self._done, job_id))

    def offer(self, job_id: str) -> None:
        """The sweeper may have seen the new row first and sent it already."""
        with self._jobs_lock:
            live = self._live(job_id)
        if not live:
            super().offer(job_id)

    def _replace_pool(self) -> None:
        """The broken pool's processes are all gone: its unfinished jobs are handled as failed."""
        log.warning("a local worker process died; starting a new pool")
        with self._jobs_lock:
            for job_id, fut in list(self._flight.items()):
                if not fut.done():
                    del self._flight[job_id]
                    self._failed[job_id] = "its pool broke"
        self.pool.shutdown(wait=False, cancel_futures=True)
        self.pool = self._new_pool()
        self.wake.set()

    def _done(self, job_id: str, fut: Future) -> None:
        """Runs on the pool's own thread, so the database work is left to the sweeper. The job's process has
        committed its outcome by now: its waiters are told at once."""
        self.notices.fire(job_id)
        with self._jobs_lock:
            if self._flight.get(job_id) is not fut:
                return  # sent again since, to a newer pool
            del self._flight[job_id]
            error = None if fut.cancelled() else fut.exception()
            if error is not None:
                self._failed[job_id] = f"{type(error).__name__}: {error}"
        if error is not None:
            self.wake.set()

    def _live(self, job_id: str) -> bool:
        fut = self._flight.get(job_id)
        return fut is not None and not fut.done()

    def lost(self, queued: list[str]) -> list[str]:
        """Jobs whose future failed are left to `reclaim`, which knows whether a dead process had claimed them."""
        with self._jobs_lock:
            return [j for j in queued if not self._live(j) and j not in self._failed]

    def reclaim(self, sm: sessionmaker[Session]) -> list[str]:
        """A failed job still queued is sent again; one left running was claimed by a process of the broken
        pool (none of them lives on), so it is re-queued, once per attempt."""
        with self._jobs_lock:
            failed = {j: why for j, why in self._failed.items() if not self._live(j)}  # else sent again since
            self._failed = {}
        if not failed:
            return []
        again: list[str] = []
        try:
            with sm.begin() as s:
                rows = {r.id: r for r in s.execute(select(JobRow.id, JobRow.status, JobRow.attempt)
                                                   .where(JobRow.id.in_(list(failed))))}
                for job_id, status, attempt in (rows[j] for j in failed if j in rows):  # in the order sent
                    fence = update(JobRow).where(JobRow.id == job_id, JobRow.status == "running",
                                                 JobRow.attempt == attempt)
                    if status == "queued":
                        again.append(job_id)
                    elif status == "running" and attempt >= MAX_ATTEMPTS:
                        if changed(s, fence.values(status="failed", finished_at=time.time(), lease_until=None,
                                                   error=GAVE_UP, error_code=ErrorCode.WORKER_LOST)) == 1:
                            log.error("local job %s lost its worker process again: %s", job_id, GAVE_UP)
                    elif status == "running" and changed(s, fence.values(status="queued", lease_until=None)) == 1:
                        again.append(job_id)
        except Exception:
            with self._jobs_lock:
                self._failed = {**failed, **self._failed}
            raise
        for job_id in again:
            log.warning("local job %s lost its worker process (%s); sending it again", job_id, failed[job_id])
        return again

    def workers_alive(self) -> bool:
        """The pool takes jobs until closed (a broken one is replaced on the next submit)."""
        return not self._closed

    def pids(self) -> list[int]:
        """The current pool's processes (started on demand, so none before the first job)."""
        # ProcessPoolExecutor has no public way to list its processes.
        return list(self.pool._processes or {})

    def close(self) -> None:
        with self._lock:
            self._closed = True
            self.pool.shutdown(wait=False, cancel_futures=True)
        super().close()


class CeleryDispatcher(Dispatcher):
    def __init__(self, settings: Settings) -> None:
        super().__init__()
        self.app = make_app(settings)
        self.task = JOB_TASK
        client = redis_client(settings.redis_url)
        if client is None:  # make_dispatcher picks Celery only with a Redis URL
            raise ValueError("the Celery dispatcher needs a Redis URL (MECO_REDIS_URL)")
        self.redis = client

    def submit(self, job_id: str) -> None:
        self.app.send_task(self.task, args=[job_id])

    def workers_alive(self) -> bool:
        try:
            return bool(self.app.control.ping(timeout=1.0))
        except Exception:  # noqa: BLE001 (a broker outage means no worker is reachable)
            return False

    def lost(self, queued: list[str]) -> list[str]:
        """All of them when Redis came back empty (the epoch key vanished), else none."""
        return queued if self.redis.set(BROKER_EPOCH, uuid.uuid4().hex, nx=True) else []


def make_dispatcher(settings: Settings) -> Dispatcher:
    return CeleryDispatcher(settings) if settings.redis_url else LocalPool(settings)
