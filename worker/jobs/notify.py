"""Telling the service that a job has ended, so a request waiting on it (`?wait`) answers at once instead of at its
next poll. Embedded default: the local pool's future completes in the service process and fires the waiters.
Deployment: the Celery worker publishes the job id on a Redis channel after its commit, and one listener thread
per service process fires them. A lost notice costs only latency: the waiter still re-reads the row on its
fallback poll."""

from __future__ import annotations

import asyncio
import logging
import threading
from collections.abc import Iterator
from contextlib import contextmanager

import redis

from worker.storage.session import redis_client

log = logging.getLogger(__name__)
CHANNEL = "meco:jobs:ended"
RETRY_S = 1.0  # the listener's pause before it reconnects to a Redis that went away [s]


def publish(client: redis.Redis | None, job_id: str) -> None:
    """Announce that `job_id`'s row holds its outcome (call after the commit); without Redis, nothing to do."""
    if client is None:
        return
    try:
        client.publish(CHANNEL, job_id)
    except redis.RedisError as e:  # the answer is committed; a waiter finds it on its fallback poll
        log.warning("could not announce the end of job %s: %s", job_id, e)


class Notices:
    """Job id -> the asyncio events of the requests waiting on it; `fire` may be called from any thread."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._waiting: dict[str, list[tuple[asyncio.AbstractEventLoop, asyncio.Event]]] = {}

    @contextmanager
    def waiting(self, job_id: str) -> Iterator[asyncio.Event]:
        """An event set when `job_id` ends; register it before reading the row, so no end goes unseen."""
        entry = (asyncio.get_running_loop(), asyncio.Event())
        with self._lock:
            self._waiting.setdefault(job_id, []).append(entry)
        try:
            yield entry[1]
        finally:
            with self._lock:
                left = [e for e in self._waiting.get(job_id, []) if e is not entry]
                if left:
                    self._waiting[job_id] = left
                else:
                    self._waiting.pop(job_id, None)

    def fire(self, job_id: str) -> None:
        with self._lock:
            entries = list(self._waiting.get(job_id, []))
        for loop, event in entries:
            try:
                loop.call_soon_threadsafe(event.set)
            except RuntimeError:  # that request's event loop has closed
                pass

    def waiters(self) -> int:
        """Requests waiting now (for tests and metrics)."""
        with self._lock:
            return sum(len(v) for v in self._waiting.values())


class RedisListener(threading.Thread):
    """The one subscription of a service process: every job id published on CHANNEL fires its waiters."""

    def __init__(self, url: str, notices: Notices) -> None:
        super().__init__(daemon=True, name="meco-job-notices")
        self.url, self.notices = url, notices
        self.stopped = threading.Event()
        self.subscribed = threading.Event()  # set while a subscription is live

    def run(self) -> None:
        while not self.stopped.is_set():
            client = redis_client(self.url)
            if client is None:
                raise ValueError("job notices need a Redis URL")
            try:
                with client.pubsub(ignore_subscribe_messages=True) as sub:
                    sub.subscribe(CHANNEL)
                    self.subscribed.set()
                    while not self.stopped.is_set():
                        msg = sub.get_message(timeout=1.0)
                        if msg is not None and msg["type"] == "message":
                            self.notices.fire(msg["data"].decode())
            except redis.RedisError as e:
                log.warning("job notices: Redis unavailable (%s); waiters fall back to polling", e)
                self.stopped.wait(RETRY_S)
            finally:
                self.subscribed.clear()
                client.close()

    def stop(self) -> None:
        self.stopped.set()
        self.join(5)
