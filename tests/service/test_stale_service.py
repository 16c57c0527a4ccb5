"""Stale entries across two starts of a service: an entry stamped by another twin (here: its fingerprint set as
an older twin's would be) is counted stale, not served, and `meco cache revalidate` brings it back."""

from __future__ import annotations

import subprocess
import sys

from sqlalchemy import update

from tests.embedded import running_service
from worker.storage.models import CacheEntryRow


def test_a_stale_entry_is_not_served_until_meco_cache_revalidate_keeps_it(tmp_path, standin_url) -> None:
    task = {"family": "sort_cubes", "scene_seed": 3}
    with running_service(tmp_path, standin_url) as svc, svc.client() as c:
        first = c.post("/v1/tasks", params={"wait": 60}, json=task).json()
        assert first["status"] == "succeeded", first["error"]
        entry = c.get("/v1/cache/entries", params={"family": "sort_cubes"}).json()["data"][0]["id"]
        with svc.runtime.sessions.begin() as s:  # validated, as far as this service knows, by another twin
            s.execute(update(CacheEntryRow).values(fingerprint="0" * 24))
    with running_service(tmp_path, standin_url) as svc, svc.client() as c:
        assert c.get("/v1/cache/stats").json()["families"]["sort_cubes"]["stale"] == 1
        again = c.post("/v1/tasks", params={"wait": 60}, json={**task, "admit": False}).json()
        assert again["status"] == "succeeded" and again["source"] == "llm", again["source"]
        run = subprocess.run([sys.executable, "-m", "cli.main", "cache", "revalidate", "--url", svc.url, "--key",
                              svc.admin_key, "--family", "sort_cubes", "--quiet"], capture_output=True, text=True,
                             timeout=600, check=False)
        assert run.returncode == 0 and "sort_cubes: 1 stale, 1 kept, 0 removed" in run.stdout, run.stdout + run.stderr
        assert c.get("/v1/cache/stats").json()["families"]["sort_cubes"]["stale"] == 0
        served = c.post("/v1/tasks", params={"wait": 60}, json=task).json()
        assert (served["source"], served["reference_task"]) == ("identical", entry)
        assert served["metrics"]["llm_calls"] == 0
