"""The same task with the same seed, on two fresh embedded services against the same stand-in (one that errs,
as an LLM does: its mistakes depend only on its seed and the prompt), gives the identical plan and tokens."""

from __future__ import annotations

import pytest

from devtools.procs import standin, wait_status
from tests.embedded import running_service


@pytest.fixture(scope="module")
def erring_standin():
    proc, url = standin()  # the families' own error models
    yield url
    proc.stop()


def _solve(tmp_path, url: str, body: dict) -> dict:  # noqa: ANN001
    with running_service(tmp_path, url) as svc, svc.client() as c:
        task = c.post("/v1/tasks", json=body).json()
        return wait_status(c, task["id"], timeout=300)


def test_two_fresh_services_give_the_same_plan_and_tokens(tmp_path, erring_standin) -> None:
    body = {"family": "pack_grocery", "scene_seed": 3, "seed": 11, "memoize": False}
    first = _solve(tmp_path / "a", erring_standin, body)
    second = _solve(tmp_path / "b", erring_standin, body)
    assert first["seed"] == second["seed"] == 11
    assert first["plan"] == second["plan"] and first["plan"]["steps"]
    for key in ("llm_calls", "prompt_tokens", "completion_tokens", "reused_phases", "replanned_phases"):
        assert first["metrics"][key] == second["metrics"][key], key
    assert (first["status"], first["error"]) == (second["status"], second["error"])
