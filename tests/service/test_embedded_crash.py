"""The embedded default survives a local worker process killed mid-job: the pool is replaced and every job
sent to it, the one that was running and the ones queued behind it, finishes once; a job whose worker is
killed on every attempt gives up after MAX_ATTEMPTS."""

from __future__ import annotations

import os
import signal
import time

from devtools.procs import wait_status
from tests.embedded import running_service
from worker.jobs.dispatch import MAX_ATTEMPTS

QUEUED_SEEDS = [1, 2, 3]  # distinct scenes, so each is real work and not a cache hit


def test_a_killed_local_worker_loses_no_job(tmp_path, standin_url) -> None:
    with running_service(tmp_path, standin_url, job_lease_s=2.0, sweep_interval_s=0.5) as svc, svc.client() as c:
        job = c.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": 9}).json()["id"]
        wait_status(c, job, ("running",), timeout=60)
        for pid in svc.runtime.dispatcher.pids():
            os.kill(pid, signal.SIGKILL)
        task = wait_status(c, job, timeout=180)
        assert task["status"] == "succeeded" and task["attempt"] == 2
        entries = c.get("/v1/cache/entries", params={"family": "sort_cubes"}).json()["data"]
        assert [e["job_id"] for e in entries] == [job]


def test_jobs_queued_behind_a_killed_worker_all_finish_once(tmp_path, standin_url) -> None:
    with running_service(tmp_path, standin_url, job_lease_s=20.0, sweep_interval_s=0.5) as svc, svc.client() as c:
        jobs = [c.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": seed}).json()["id"]
                for seed in [9, *QUEUED_SEEDS]]
        wait_status(c, jobs[0], ("running",), timeout=60)
        killed = svc.runtime.dispatcher.pids()
        assert killed
        for pid in killed:
            os.kill(pid, signal.SIGKILL)
        tasks = [wait_status(c, j, timeout=120) for j in jobs]
        assert [t["status"] for t in tasks] == ["succeeded"] * len(jobs), [t["error"] for t in tasks]
        assert tasks[0]["attempt"] == 2 and all(t["attempt"] == 1 for t in tasks[1:])
        assert not set(killed) & set(svc.runtime.dispatcher.pids())
        entries = c.get("/v1/cache/entries", params={"family": "sort_cubes", "limit": 500}).json()["data"]
        admitted = [e["job_id"] for e in entries]
        assert sorted(admitted) == sorted(t["id"] for t in tasks if t["admitted"]) and jobs[0] in admitted


def test_a_job_whose_worker_keeps_dying_fails_after_max_attempts(tmp_path, standin_url) -> None:
    with running_service(tmp_path, standin_url, job_lease_s=20.0, sweep_interval_s=0.5) as svc, svc.client() as c:
        job = c.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": 9}).json()["id"]
        for attempt in range(1, MAX_ATTEMPTS + 1):
            deadline = time.monotonic() + 120
            while (task := c.get(f"/v1/tasks/{job}").json())["attempt"] < attempt or task["status"] != "running":
                assert time.monotonic() < deadline and task["status"] in ("queued", "running"), task
                time.sleep(0.05)
            for pid in svc.runtime.dispatcher.pids():
                os.kill(pid, signal.SIGKILL)
        task = wait_status(c, job, timeout=60)
        assert task["status"] == "failed" and task["attempt"] == MAX_ATTEMPTS and "gave up" in task["error"]["message"]
        assert task["error"]["code"] == "WORKER_LOST"
