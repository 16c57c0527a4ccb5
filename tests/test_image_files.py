"""What a user's `docker compose up` builds and starts, read from the files (no Docker engine runs here): one
image built once, no host virtualenv, database or secrets in it, the model name of the LLM it talks to, and
health checks that say ready only when the service can plan."""

from __future__ import annotations

import fnmatch
from pathlib import Path

import yaml

from worker.standin.config import MODEL

ROOT = Path(__file__).resolve().parent.parent
COMPOSE = yaml.safe_load((ROOT / "docker-compose.yml").read_text())
OURS = {n: s for n, s in COMPOSE["services"].items() if s.get("image", "").startswith("meco:")}


def test_the_build_context_leaves_out_the_hosts_venv_databases_and_secrets() -> None:
    rules = [r.strip() for r in (ROOT / ".dockerignore").read_text().splitlines() if r.strip() and r[0] != "#"]

    def ignored(path: str) -> bool:
        return any(fnmatch.fnmatch(path, r.strip("/")) or fnmatch.fnmatch(path, r.strip("/") + "/*")
                   or fnmatch.fnmatch(path.split("/")[0], r.strip("/")) for r in rules)

    for path in (".venv/bin/python", "var/meco.db", ".env", ".env.local", "docs/bench/paper/run/results.jsonl"):
        assert ignored(path), path
    for path in ("sim/families/sort_cubes/__init__.py", "pyproject.toml", "migrations/env.py"):
        assert not ignored(path), path


def test_one_image_built_once_runs_every_service_of_ours() -> None:
    assert set(OURS) == {"migrate", "standin", "api", "worker1", "worker2"}
    assert len({s["image"] for s in OURS.values()}) == 1
    assert [n for n, s in OURS.items() if "build" in s] == ["migrate"]
    assert all(s["pull_policy"] == "never" for n, s in OURS.items() if n != "migrate")


def test_ready_means_able_to_plan_and_nothing_waits_on_what_waits_on_it() -> None:
    api = OURS["api"]
    assert "/readyz" in " ".join(api["healthcheck"]["test"])  # the database, Redis and a worker answer
    for name in ("worker1", "worker2"):
        assert "api" not in OURS[name]["depends_on"]  # else /readyz would wait on the workers that wait on it
        assert f"ping -d {name}@" in " ".join(OURS[name]["healthcheck"]["test"])
    assert OURS["standin"]["healthcheck"] and api["depends_on"]["migrate"]["condition"] == \
        "service_completed_successfully"
    assert OURS["migrate"]["command"] == ["meco", "migrate"]


def test_the_model_named_is_the_one_the_compose_file_talks_to() -> None:
    env = OURS["api"]["environment"]
    assert env["MECO_LLM_BASE_URL"].endswith("standin:8800/v1}")
    assert env["MECO_LLM_MODEL"] == f"${{MECO_LLM_MODEL:-{MODEL}}}"
