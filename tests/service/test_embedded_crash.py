"""The embedded default survives a local worker process killed mid-job: the pool is replaced and the job,
re-queued when its lease runs out, finishes once."""

from __future__ import annotations

import os
import signal
import time

from tests.service.conftest import embedded_service


def test_a_killed_local_worker_loses_no_job(tmp_path, standin_url) -> None:
    svc, server, thread = embedded_service(tmp_path, standin_url, job_lease_s=2.0, sweep_interval_s=0.5)
    try:
        pool = server.config.app.state.runtime.dispatcher
        with svc.client() as c:
            job = c.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": 9}).json()["id"]
            deadline = time.monotonic() + 60
            while c.get(f"/v1/tasks/{job}").json()["status"] != "running":
                assert time.monotonic() < deadline, "the job never started"
                time.sleep(0.1)
            for pid in list(pool.pool._processes):
                os.kill(pid, signal.SIGKILL)
            deadline = time.monotonic() + 180
            while (task := c.get(f"/v1/tasks/{job}").json())["status"] in ("queued", "running"):
                assert time.monotonic() < deadline, task
                time.sleep(0.3)
            assert task["status"] == "succeeded" and task["attempt"] == 2
            entries = c.get("/v1/cache/entries", params={"family": "sort_cubes"}).json()["data"]
            assert [e["job_id"] for e in entries] == [job]
    finally:
        server.should_exit = True
        thread.join(30)
