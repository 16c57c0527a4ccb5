"""POST /v1/plans/validate on the embedded default: a controller checks a cached plan against the scene in
front of it, by task id or with the plan in full, and reads which step, robot and object break."""

from __future__ import annotations

import copy

from devtools.procs import wait_status


def _validate(c, body: dict) -> dict:  # noqa: ANN001
    r = c.post("/v1/plans/validate", params={"wait": 60}, json=body)
    assert r.status_code == 200, r.text
    return r.json()


def test_a_served_plan_is_valid_on_its_scene_and_refused_where_an_object_moved(embedded) -> None:
    with embedded.client() as c:
        task = c.post("/v1/tasks", params={"wait": 60}, json={"family": "pack_grocery", "scene_seed": 0}).json()
        task = wait_status(c, task["id"]) if task.get("status") not in ("succeeded", "failed") else task
        assert task["status"] == "succeeded", task["error"]
        objects = {n: {"position": p["position"], "yaw": p["yaw"]} for n, p in task["spec"]["objects"].items()}
        same = _validate(c, {"family": "pack_grocery", "objects": objects, "task_id": task["id"]})
        assert (same["status"], same["valid"], same["success"]) == ("succeeded", True, True)
        assert same["steps_checked"] == len(task["plan"]["steps"]) and same["reasons"] == []
        # The plan in full, as the controller holds it, on a scene where the first item it picks moved 5 cm.
        first = next(a for a in task["plan"]["steps"][0]["actions"].values() if a.startswith("PICK"))
        item = first.split()[1]
        moved = copy.deepcopy(objects)
        moved[item]["position"][0] += 0.05
        out = _validate(c, {"family": "pack_grocery", "objects": moved, "plan": task["plan"]})
        assert (out["valid"], out["success"]) == (False, False)
        reason = out["reasons"][0]
        assert (reason["step"], reason["kind"], reason["object"]) == (1, "grasp", item)
        assert reason["robot"] in ("Alice", "Bob") and f"{item}'s grasp point" in reason["message"]
        again = c.get(f"/v1/plans/validations/{out['id']}").json()
        assert again["reasons"] == out["reasons"]
        assert c.get(f"/v1/tasks/{out['id']}").status_code == 404  # a validation is not a task


def test_validation_requests_are_checked(embedded) -> None:
    with embedded.client() as c:
        r = c.post("/v1/plans/validate", json={"family": "sort_cubes", "scene_seed": 1, "task_id": "nope"})
        assert (r.status_code, r.json()["detail"]) == (404, "task_id: no task nope")
        r = c.post("/v1/plans/validate", json={"family": "sort_cubes", "scene_seed": 1})
        assert r.status_code == 422 and "exactly one of plan and task_id" in r.text
        bad = {"steps": [{"actions": {"Alice": "WAIT"}, "trajectory": {"joint_names": ["a"], "points": [
            {"t": 0, "q": [0.0]}, {"t": -1, "q": [0.0]}]}}]}
        r = c.post("/v1/plans/validate", json={"family": "sort_cubes", "scene_seed": 1, "plan": bad})
        assert r.status_code == 422 and "points" in r.text
        unread = {"steps": [{"actions": {"Alice": "JUGGLE", "Bob": "WAIT", "Chad": "WAIT"}, "trajectory": None}]}
        out = _validate(c, {"family": "sort_cubes", "scene_seed": 1, "plan": unread})
        assert out["valid"] is False and out["reasons"][0]["kind"] == "parse"
        assert c.get("/v1/plans/validations/nope").status_code == 404
