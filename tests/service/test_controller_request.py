"""A controller's request over HTTP: start states checked at the edge, a start in collision and an out-of-range
joint refused by the worker with their codes, allowed_planning_time ending a task TIMED_OUT, and the codes in
the OpenAPI schema."""

from __future__ import annotations

import pytest
from sqlalchemy import func, select

from devtools.procs import wait_status
from sim.errors import ErrorCode
from worker.storage.models import JobRow

HOME_ALICE = [0.0, -1.5708, -1.5708, 1.5708, -1.5708, -1.5708, 0.0]  # Alice's home (rail first), Pack Grocery


def test_the_schema_lists_every_error_code(embedded) -> None:
    with embedded.client() as c:
        schema = c.get("/openapi.json").json()["components"]["schemas"]
    assert set(schema["ErrorCode"]["enum"]) == {c.value for c in ErrorCode}
    assert all(c.value in schema["ErrorPublic"]["properties"]["code"]["description"] for c in ErrorCode)


@pytest.mark.parametrize(("start", "text"), [
    ({"Carol": HOME_ALICE}, "start_state: unknown robot Carol"),
    ({"Alice": HOME_ALICE[:6]}, "start_state.Alice: 6 joint positions for its 7 joints"),
])
def test_a_start_state_the_family_cannot_have_is_a_422(embedded, start, text) -> None:
    with embedded.client() as c:
        r = c.post("/v1/tasks", json={"family": "pack_grocery", "scene_seed": 3, "start_state": start})
    assert r.status_code == 422 and text in str(r.json()["detail"]), r.text


@pytest.mark.parametrize(("joint", "value", "code", "text"), [
    (2, -1.5708 + 2.5, ErrorCode.START_STATE_IN_COLLISION, "Alice-table"),
    (3, 3.0, ErrorCode.INVALID_REQUEST, "alice/elbow = 3 is outside its range"),
])
def test_a_start_state_the_twin_refuses_fails_with_its_code(embedded, joint, value, code, text) -> None:
    q = list(HOME_ALICE)
    q[joint] = value
    with embedded.client() as c:
        job = c.post("/v1/tasks", json={"family": "pack_grocery", "scene_seed": 3, "start_state": {"Alice": q}})
        task = wait_status(c, job.json()["id"], timeout=120)
    assert task["status"] == "failed" and task["error"]["code"] == code and text in task["error"]["message"], task


def test_allowed_planning_time_ends_the_task_timed_out_and_leaves_no_job_running(embedded) -> None:
    with embedded.client() as c:
        warm = c.post("/v1/tasks", json={"family": "pack_grocery", "scene_seed": 4, "memoize": False})
        whole = wait_status(c, warm.json()["id"], timeout=300)  # the worker has Pack loaded, as a running one does
        job = c.post("/v1/tasks", json={"family": "pack_grocery", "scene_seed": 5, "memoize": False,
                                        "allowed_planning_time": 0.5})
        task = wait_status(c, job.json()["id"], timeout=60)
    assert task["status"] == "failed" and task["error"]["code"] == "TIMED_OUT", task
    # it stopped where the time ran out, not at its end: a fraction of what a task planned to its end takes (a
    # ratio on this shared machine, not a wall-clock bound)
    assert task["finished_at"] - task["created_at"] < 0.5 * (whole["finished_at"] - whole["created_at"])
    with embedded.runtime.sessions() as s:
        assert s.execute(select(func.count()).where(JobRow.status.in_(("running", "queued")))).scalar() == 0
