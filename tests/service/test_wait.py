"""`?wait` is answered by the worker's end notice: with the fallback poll set far past the wait, a finished task
still comes back (200) well before the wait runs out."""

from __future__ import annotations

import time

import pytest

from service import crud
from service.public import TaskPublic
from tests.embedded import running_service
from worker.storage.models import JobRow

POLL_S = 60.0  # the fallback: far longer than any wait below


@pytest.fixture(scope="module")
def slow_poll(tmp_path_factory, standin_url):
    with running_service(tmp_path_factory.mktemp("wait"), standin_url, wait_poll_s=POLL_S) as svc:
        yield svc


def test_wait_answers_on_the_end_notice_not_the_poll(slow_poll) -> None:
    spec = {"family": "sort_cubes", "scene_seed": 5}
    with slow_poll.client() as c:
        for _ in range(2):  # solved, then identical
            t0 = time.monotonic()
            r = c.post("/v1/tasks", params={"wait": 30}, json=spec)
            took = time.monotonic() - t0
            assert r.status_code == 200 and r.json()["status"] == "succeeded", r.text
            assert took < 25, f"answered after {took:.1f} s: at the wait's end, so no notice woke it"
        assert r.json()["source"] == "identical"
        assert slow_poll.runtime.dispatcher.notices.waiters() == 0


def test_the_encoded_answer_is_the_task_as_its_model_gives_it(slow_poll) -> None:
    """?wait and GET splice a plan encoded once per plan row into the task's JSON: the same task either way."""
    spec = {"family": "sort_cubes", "scene_seed": 5}
    with slow_poll.client() as c:
        waited = c.post("/v1/tasks", params={"wait": 30}, json=spec)
        got = c.get(f"/v1/tasks/{waited.json()['id']}")
    assert waited.status_code == got.status_code == 200 and waited.content == got.content
    with slow_poll.runtime.sessions() as s:
        model = crud.task_public(session=s, job=s.get(JobRow, waited.json()["id"]))
    assert model.plan is not None and len(model.plan.steps) > 0
    assert TaskPublic.model_validate_json(got.content) == model
