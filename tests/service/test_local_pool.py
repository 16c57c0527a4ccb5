"""The embedded pool's loose ends: a queued job that never got a message is sent by a later sweeper pass
(not only the first one after a start), and `meco serve` killed with SIGKILL takes its pool processes along."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import httpx

from devtools.procs import admin_key, service, wait_status
from service import crud
from service.schemas import TaskCreate
from tests.embedded import running_service

TASK = {"family": "sort_cubes", "scene_seed": 9}


def test_a_queued_job_without_a_message_is_sent_later(tmp_path, standin_url) -> None:
    with running_service(tmp_path, standin_url, sweep_interval_s=0.5) as svc, svc.client() as c:
        first = c.post("/v1/tasks", json=TASK).json()["id"]
        assert wait_status(c, first, timeout=120)["status"] == "succeeded"
        with svc.runtime.sessions.begin() as s:  # as if the request died between its commit and the send
            orphan = crud.create_job(session=s, task=TaskCreate(**TASK), tenant="default").id
        task = wait_status(c, orphan, timeout=60)
        assert task["status"] == "succeeded" and task["attempt"] == 1


def children(pid: int) -> list[int]:
    out = []
    for status in Path("/proc").glob("[0-9]*/status"):
        try:
            fields = dict(line.split(":\t", 1) for line in status.read_text().splitlines() if ":\t" in line)
        except OSError:
            continue  # it ended meanwhile
        if int(fields["PPid"]) == pid:
            out.append(int(status.parent.name))
    return out


def alive(pid: int) -> bool:
    """Running, not a zombie waiting for a parent that does not reap."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def test_pool_processes_end_with_a_killed_service(tmp_path, standin_url) -> None:
    env = {"MECO_DATA_DIR": str(tmp_path), "MECO_LLM_BASE_URL": standin_url, "MECO_LLM_MODEL": "meco-standin",
           "MECO_LOCAL_WORKERS": "2"}
    proc, url = service(env)
    try:
        key = admin_key(proc.log.read_text())
        with httpx.Client(base_url=url, timeout=60, headers={"Authorization": f"Bearer {key}"}) as c:
            jobs = [c.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": s}).json()["id"] for s in (9, 1)]
            for job in jobs:
                assert wait_status(c, job, timeout=120)["status"] == "succeeded"
        pool = [p for p in children(proc.p.pid) if b"spawn_main" in Path(f"/proc/{p}/cmdline").read_bytes()]
        assert len(pool) == 2, proc.tail()
        os.kill(proc.p.pid, signal.SIGKILL)
        proc.p.wait(10)
        deadline = time.monotonic() + 10
        while any(alive(p) for p in pool) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not [p for p in pool if alive(p)], "pool processes outlived the killed service"
    finally:
        try:
            os.killpg(proc.p.pid, signal.SIGKILL)  # whatever is left of its session
        except ProcessLookupError:
            pass
