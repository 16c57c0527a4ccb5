"""GET /v1/tasks/{id}/trajectories: a finished task's plan as one JointTrajectory per robot and step, with the
joint names of the robot's own controller, and grasps as times."""

from __future__ import annotations

from sqlalchemy import update

from clients.sdk import MeCoClient
from devtools.procs import wait_status
from worker.storage.models import JobRow

UR5E = ["rail_joint", "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint",
        "wrist_3_joint"]


def _seconds(d: dict) -> float:
    return d["sec"] + d["nanosec"] * 1e-9


def test_a_plan_exports_per_robot_as_joint_trajectories(embedded) -> None:
    with embedded.client() as c:
        task = c.post("/v1/tasks", params={"wait": 60}, json={"family": "pack_grocery", "scene_seed": 1}).json()
        task = wait_status(c, task["id"]) if task.get("status") not in ("succeeded", "failed") else task
        assert task["status"] == "succeeded", task["error"]
        r = c.get(f"/v1/tasks/{task['id']}/trajectories", params={"format": "joint_trajectory"})
        assert r.status_code == 200, r.text
        out = r.json()
    assert out["format"] == "joint_trajectory" and len(out["steps"]) == len(task["plan"]["steps"])
    for step, planned in zip(out["steps"], task["plan"]["steps"], strict=True):
        traj = planned["trajectory"]
        assert [r["robot"] for r in step["robots"]] == ["Alice", "Bob"]
        alice, bob = step["robots"]
        assert alice["joint_trajectory"]["joint_names"] == UR5E
        assert bob["joint_trajectory"]["joint_names"] == ["rail_joint"] + [f"panda_joint{i}" for i in range(1, 8)]
        assert alice["action"] == planned["actions"]["Alice"]
        cols = [traj["joint_names"].index(f"alice/{j}") for j in
                ("rail", "shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")]
        for p, q in zip(alice["joint_trajectory"]["points"], traj["points"], strict=True):
            assert p["positions"] == [q["q"][c] for c in cols] and p["velocities"] == [q["qd"][c] for c in cols]
            assert p["accelerations"] == [q["qdd"][c] for c in cols]
            assert abs(_seconds(p["time_from_start"]) - q["t"]) < 1e-9
        events = [e for e in traj["events"] if e["agent"] == "Alice"]
        assert [(e["obj"], e["grasp"]) for e in alice["grasp_events"]] == [(e["obj"], e["grasp"]) for e in events]
        assert [round(_seconds(g["time_from_start"]), 9) for g in alice["grasp_events"]] == [
            traj["points"][e["index"]]["t"] for e in events]
        assert abs(step["duration_s"] - traj["points"][-1]["t"]) < 1e-9
    with MeCoClient(embedded.url, embedded.submit_key) as sdk:
        assert sdk.trajectories(task["id"]).model_dump(mode="json") == out


def test_a_task_without_a_plan_or_an_unknown_format_is_refused(embedded) -> None:
    with embedded.client() as c:
        assert c.get("/v1/tasks/nope/trajectories").status_code == 404
        first = c.post("/v1/tasks", params={"wait": 60}, json={"family": "pack_grocery", "scene_seed": 1}).json()
        objects = {n: {"position": p["position"], "yaw": p["yaw"]} for n, p in first["spec"]["objects"].items()}
        names = sorted(objects)
        objects[names[1]] = dict(objects[names[0]])  # two items in one place: refused before any planning
        task = c.post("/v1/tasks", params={"wait": 60}, json={"family": "pack_grocery", "objects": objects}).json()
        task = wait_status(c, task["id"]) if task.get("status") not in ("succeeded", "failed") else task
        assert task["status"] == "failed" and task["error"]["code"] == "INVALID_REQUEST"
        r = c.get(f"/v1/tasks/{task['id']}/trajectories")
        assert r.status_code == 409 and r.json()["detail"].startswith(f"task {task['id']} has not succeeded (failed: ")
        r = c.get(f"/v1/tasks/{first['id']}/trajectories", params={"format": "ros1"})
        assert r.status_code == 422 and "format" in r.text
        assert c.get(f"/v1/tasks/{task['id']}/trajectories", params={"partial": True}).status_code == 409  # no step
        with embedded.runtime.sessions.begin() as s:  # a task that failed after its steps ran (a plan kept)
            s.execute(update(JobRow).where(JobRow.id == first["id"]).values(status="failed"))
        assert c.get(f"/v1/tasks/{first['id']}/trajectories").status_code == 409
        r = c.get(f"/v1/tasks/{first['id']}/trajectories", params={"partial": True})
        assert r.status_code == 200 and len(r.json()["steps"]) == len(first["plan"]["steps"])
