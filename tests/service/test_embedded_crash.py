"""The embedded default survives a local worker process killed mid-job: the pool is replaced and the job,
re-queued when its lease runs out, finishes once."""

from __future__ import annotations

import os
import signal

from tests.embedded import running_service
from tests.service.procs import wait_status


def test_a_killed_local_worker_loses_no_job(tmp_path, standin_url) -> None:
    with running_service(tmp_path, standin_url, job_lease_s=2.0, sweep_interval_s=0.5) as svc, svc.client() as c:
        job = c.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": 9}).json()["id"]
        wait_status(c, job, ("running",), timeout=60)
        for pid in list(svc.runtime.dispatcher.pool._processes):
            os.kill(pid, signal.SIGKILL)
        task = wait_status(c, job, timeout=180)
        assert task["status"] == "succeeded" and task["attempt"] == 2
        entries = c.get("/v1/cache/entries", params={"family": "sort_cubes"}).json()["data"]
        assert [e["job_id"] for e in entries] == [job]
