"""The layers as docs/architecture.md draws them: the HTTP edge never loads the twin or the engine (whatever needs
them is a job), and the SDK has one method per API operation."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import httpx

from clients.sdk import MeCoClient
from devtools.procs import admin_key, service, wait_status

# The modules the service process must not load: physics, motion planning, the engine and the LLM planners.
HEAVY = ("mujoco", "ompl", "worker.engine.engine", "worker.engine.similarity", "worker.llm.loop", "sim.twin",
         "sim.families.sort_cubes")


def test_the_service_loads_no_physics_and_no_engine() -> None:
    code = ("import sys, service.app, service.runtime, worker.jobs.dispatch, worker.jobs.sweeper; "
            f"print(sorted(set({HEAVY!r}) & set(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


# Each operation of the API (operationId) and the SDK method that makes it.
SDK = {"tasks-submit_task": "submit", "tasks-read_task": "get", "tasks-read_trajectories": "trajectories",
       "plans-validate_plan": "validate",
       "plans-read_validation": "validation", "scenarios-make_scenario": "scenario",
       "scenarios-read_scenario": "scenario_job", "cache-read_stats": "stats", "cache-read_entries": "entries",
       "cache-read_entry": "entry", "cache-delete_entry": "delete_entry",
       "cache-pin_entry": "pin", "cache-unpin_entry": "unpin", "cache-export_cache": "export_cache",
       "cache-import_cache": "import_cache", "cache-read_import": "import_job", "cache-revalidate_cache": "revalidate",
       "cache-read_revalidation": "revalidation", "ops-info": "info"}
NOT_FOR_THE_SDK = {"ops-healthz", "ops-readyz", "ops-metrics", "dashboard-dashboard"}  # for probes and people


def test_the_sdk_has_a_method_per_api_operation(embedded) -> None:
    with embedded.client() as c:
        spec = c.get("/openapi.json").json()
    operations = {op["operationId"] for path in spec["paths"].values() for op in path.values()}
    assert operations - NOT_FOR_THE_SDK == set(SDK)
    assert all(callable(getattr(MeCoClient, method, None)) for method in SDK.values())


def test_meco_serve_runs_tasks_without_loading_mujoco(tmp_path, standin_url) -> None:
    """The real process: its pool processes load the twin; `meco serve` itself maps no MuJoCo library."""
    env = {"MECO_DATA_DIR": str(tmp_path), "MECO_LLM_BASE_URL": standin_url, "MECO_LLM_MODEL": "meco-standin",
           "MECO_LOCAL_WORKERS": "1"}
    proc, url = service(env)
    try:
        key = admin_key(proc.log.read_text())
        with httpx.Client(base_url=url, timeout=60, headers={"Authorization": f"Bearer {key}"}) as c:
            job = c.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": 9}).json()["id"]
            assert wait_status(c, job, timeout=120)["status"] == "succeeded"
            made = c.post("/v1/scenarios", params={"wait": 60}, json={"family": "sort_cubes", "mode": "near"})
            assert made.json()["status"] == "succeeded"
        maps = Path(f"/proc/{proc.p.pid}/maps").read_text()
        assert "site-packages/mujoco/" not in maps and "site-packages/ompl/" not in maps
    finally:
        proc.stop()


def test_the_llm_layer_and_the_stand_in_import_neither_each_other_and_scripts_no_tests() -> None:
    root = Path(__file__).resolve().parents[2]

    def imports(path: Path) -> set[str]:
        tree = ast.parse(path.read_text())
        return {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)} | \
            {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}

    for inner, other in (("worker/llm", "worker.standin"), ("worker/standin", "worker.llm")):
        for path in (root / inner).glob("*.py"):
            assert not {m for m in imports(path) if m.startswith(other)}, path
    for path in (root / "scripts").glob("*.py"):
        assert not {m for m in imports(path) if m.split(".")[0] == "tests"}, path
