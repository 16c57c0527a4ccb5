"""A cache moved between two services with `meco cache export` and `meco cache import`: the imported entry
serves an identical task as it is, with its frequency and pin; entries changed after export are refused with
why (a checksum that no longer matches, a plan that fails in the receiving twin)."""

from __future__ import annotations

import json
import subprocess
import sys

from clients.sdk import MeCoClient
from tests.embedded import running_service
from worker.storage.exchange import digest


def _meco(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "cli.main", "cache", *args], capture_output=True, text=True,
                          timeout=600, check=False)


def test_an_exported_cache_serves_in_a_fresh_service_and_refuses_what_was_changed(tmp_path, standin_url) -> None:
    out = tmp_path / "sort.json"
    with running_service(tmp_path / "a", standin_url) as a, a.client() as c:
        solved = c.post("/v1/tasks", params={"wait": 60}, json={"family": "sort_cubes", "scene_seed": 7}).json()
        assert solved["status"] == "succeeded", solved["error"]
        entry = c.get("/v1/cache/entries", params={"family": "sort_cubes"}).json()["data"][0]["id"]
        with MeCoClient(a.url, a.admin_key) as admin:
            admin.pin(entry)
        run = _meco("export", "--url", a.url, "--key", a.admin_key, "--family", "sort_cubes", "--out", str(out))
        assert run.returncode == 0 and "exported 1 sort_cubes entries" in run.stdout, run.stdout + run.stderr
    document = json.loads(out.read_text())
    assert (document["format"], document["version"], len(document["entries"])) == ("meco-cache", 1, 1)
    original = document["entries"][0]
    assert original["pinned"] and original["checksum"] == digest(original)
    edited = json.loads(json.dumps(original))  # an object moved by hand, the checksum left as it was
    edited["id"], edited["spec"]["objects"]["blue_square"]["position"][0] = "edited", \
        edited["spec"]["objects"]["blue_square"]["position"][0] + 0.1
    moved = {**edited, "id": "moved"}  # the same, its checksum made again: only the twin can tell
    moved["checksum"] = digest(moved)
    out.write_text(json.dumps({**document, "entries": [original, edited, moved]}))
    with running_service(tmp_path / "b", standin_url) as b, b.client() as c:
        run = _meco("import", "--url", b.url, "--key", b.admin_key, "--quiet", str(out))
        assert run.returncode == 0 and "imported 1 of 3 entries into sort_cubes" in run.stdout, run.stdout + run.stderr
        assert "refused edited: checksum mismatch: the entry was changed after export" in run.stdout
        assert "refused moved: the plan fails in this twin: step " in run.stdout
        here = c.get(f"/v1/cache/entries/{original['id']}").json()
        assert (here["frequency"], here["pinned"], here["in_cache_table"]) == (original["frequency"], True, True)
        spec = {k: v for k, v in solved["spec"].items() if k != "scene_seed"}
        again = c.post("/v1/tasks", params={"wait": 60}, json=spec).json()
        assert (again["status"], again["source"], again["reference_task"]) == ("succeeded", "identical",
                                                                               original["id"])
        assert again["metrics"]["llm_calls"] == 0
        run = _meco("import", "--url", b.url, "--key", b.submit_key, "--quiet", str(out))
        assert run.returncode == 1 and "admin" in run.stderr  # a submit key imports nothing
