"""Job end notices: the waiters of a job are woken by `fire`, from any thread, and through a real Redis channel
that a worker publishes on; a waiter registered before the end is never missed."""

from __future__ import annotations

import asyncio
import threading

import pytest

from devtools.servers import RedisServer
from worker.jobs.notify import Notices, RedisListener, publish
from worker.storage.session import redis_client


async def _woken(notices: Notices, job_id: str, end: threading.Thread | None, timeout_s: float) -> bool:
    with notices.waiting(job_id) as ended:
        if end is not None:
            end.start()
        try:
            await asyncio.wait_for(ended.wait(), timeout_s)
            return True
        except TimeoutError:
            return False


def test_fire_from_another_thread_wakes_only_that_jobs_waiters() -> None:
    notices = Notices()
    assert asyncio.run(_woken(notices, "j1", threading.Thread(target=notices.fire, args=("j1",)), 10))
    assert not asyncio.run(_woken(notices, "j2", threading.Thread(target=notices.fire, args=("j1",)), 0.2))
    assert notices.waiters() == 0


def test_publish_without_redis_is_a_no_op() -> None:
    publish(None, "j1")


@pytest.fixture(scope="module")
def redis_url():
    with RedisServer() as rd:
        yield rd.url


def test_a_job_id_published_on_redis_wakes_its_waiter(redis_url: str) -> None:
    notices = Notices()
    listener = RedisListener(redis_url, notices)
    listener.start()
    try:
        assert listener.subscribed.wait(10)
        client = redis_client(redis_url)
        end = threading.Thread(target=publish, args=(client, "job-7"))
        assert asyncio.run(_woken(notices, "job-7", end, 10))
        assert not asyncio.run(_woken(notices, "job-8", threading.Thread(target=publish, args=(client, "job-7")),
                                      0.3))
    finally:
        listener.stop()
    assert not listener.is_alive()
