"""The SDK against the embedded service: typed responses, and the server's message in every error."""

from __future__ import annotations

import pytest

from clients.sdk import AuthError, InvalidRequest, MeCoClient, NotFound
from service.public import CacheStats, JobAccepted, TaskPublic
from tests.embedded import running_service


@pytest.fixture(scope="module")
def svc(tmp_path_factory, standin_url):
    with running_service(tmp_path_factory.mktemp("sdk"), standin_url) as s:
        yield s


def test_submit_wait_get_scenario_stats(svc) -> None:
    with MeCoClient(svc.url, svc.submit_key) as c:
        accepted = c.submit({"family": "sort_cubes", "scene_seed": 4})
        assert isinstance(accepted, JobAccepted) and accepted.status == "queued"
        task = c.wait(accepted.id, timeout_s=300)
        assert isinstance(task, TaskPublic) and task.status == "succeeded" and task.source == "llm"
        assert task.plan.steps[0].trajectory.joint_names and task.metrics.llm_calls > 0
        assert c.get(task.id).plan == task.plan
        similar = c.scenario("sort_cubes", "near", seed=1)
        hit = c.run(similar)
        assert hit.reference_task is not None and hit.metrics.llm_calls == 0
        stats = c.stats()
        assert isinstance(stats, CacheStats) and stats.families["sort_cubes"].hits == 1
        assert c.entries("sort_cubes").count == 2 and c.entry(hit.reference_task).frequency == 1
        assert c.info()["llm_backend"].startswith("offline stand-in (meco-standin) at http://127.0.0.1:")


def test_errors_carry_the_server_message(svc) -> None:
    with MeCoClient(svc.url, "meco_wrong") as c, pytest.raises(AuthError) as e:
        c.stats() and c.get("x")
    assert e.value.status == 401 and e.value.detail == "unknown API key"
    with MeCoClient(svc.url, svc.submit_key) as c:
        with pytest.raises(NotFound) as e:
            c.get("nope")
        assert e.value.detail == "no task nope"
        with pytest.raises(InvalidRequest) as e:
            c.submit({"family": "sort_cubes", "scene_seed": 1, "planner": "gpt"})
        assert e.value.status == 422 and "planner" in e.value.detail and e.value.errors[0]["loc"][-1] == "planner"
        with pytest.raises(AuthError) as e:
            c.delete_entry("x")
        assert (e.value.status, e.value.detail) == (403, "this call needs an admin key")
