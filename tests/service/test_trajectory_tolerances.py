"""GET /v1/tasks/{id}/trajectories gives each robot's trajectory the tolerances of a FollowJointTrajectory goal:
one control_msgs/JointTolerance per joint, named as its controller names it, with the documented defaults."""

from __future__ import annotations

from devtools.procs import wait_status

PATH = {"position": 0.02, "velocity": 0.5, "acceleration": -1.0}  # [rad or m, /s, /s^2]; -1: not checked
GOAL = {"position": 0.003, "velocity": 0.01, "acceleration": -1.0}
GOAL_TIME = {"sec": 0, "nanosec": 500_000_000}


def test_every_exported_joint_has_path_and_goal_tolerances_with_the_documented_defaults(embedded) -> None:
    with embedded.client() as c:
        task = c.post("/v1/tasks", params={"wait": 60}, json={"family": "sort_cubes", "scene_seed": 2}).json()
        task = wait_status(c, task["id"]) if task.get("status") not in ("succeeded", "failed") else task
        assert task["status"] == "succeeded", task["error"]
        out = c.get(f"/v1/tasks/{task['id']}/trajectories", params={"format": "joint_trajectory"}).json()
        schema = c.get("/openapi.json").json()["components"]["schemas"]
    robots = [r for s in out["steps"] for r in s["robots"]]
    assert {r["robot"] for r in robots} == {"Alice", "Bob", "Chad"} and len(robots) == 3 * len(task["plan"]["steps"])
    for r in robots:
        names = r["joint_trajectory"]["joint_names"]
        assert [t["name"] for t in r["path_tolerance"]] == names
        assert [t["name"] for t in r["goal_tolerance"]] == names
        assert all({k: t[k] for k in PATH} == PATH for t in r["path_tolerance"]), r["path_tolerance"]
        assert all({k: t[k] for k in GOAL} == GOAL for t in r["goal_tolerance"]), r["goal_tolerance"]
        assert r["goal_time_tolerance"] == GOAL_TIME
    fields = schema["RobotTrajectoryPublic"]["properties"]
    assert set(schema["RobotTrajectoryPublic"]["required"]) >= {"path_tolerance", "goal_tolerance",
                                                                 "goal_time_tolerance"}
    assert "position 0.02 rad (m), velocity 0.5 rad/s" in fields["path_tolerance"]["description"]
    assert "position 0.003 rad (m), velocity 0.01 rad/s" in fields["goal_tolerance"]["description"]
    assert fields["goal_time_tolerance"]["description"].endswith(": 0.5 s")
    assert set(schema["JointTolerancePublic"]["properties"]) == {"name", "position", "velocity", "acceleration"}
