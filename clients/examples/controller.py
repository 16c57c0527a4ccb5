"""A robot controller's side of the service: post a task, wait for its validated plan, fetch it as one
trajectory_msgs/JointTrajectory per robot and step (what a ROS 2 joint trajectory controller takes), print each
with its grasps as times, then follow every step in a MuJoCo process of its own (each robot's MJCF from
sim/robots/, none of the service's twin) as FollowJointTrajectory goals with the export's tolerances, report the
tracking error and whether each goal was met, and ask the service's validator whether the plan as followed still
does the task. --plot draws one robot's commanded against followed joints over a step.

    python -m clients.examples.controller --url http://127.0.0.1:8000 --key meco_... --family pack_grocery \
        --seed 3 --plot var/controller.png
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from clients.examples.as_followed import RobotColumns, followed_plan, robot_columns
from clients.examples.follow import StepFollowed, follow_step, seconds
from clients.examples.plot import plot
from clients.examples.servo import Servo, load
from clients.sdk import APIError, MeCoClient
from service.public import PlanPublic, RobotTrajectoryPublic, TrajectoriesPublic, ValidationPublic

SHOWN_POINTS = 3  # per robot and step: the first, the middle and the last point

Followed = dict[int, dict[str, StepFollowed]]  # by step, by robot


def travel(robot: RobotTrajectoryPublic) -> float:
    """How far the robot's joints move in the step (sum over joints of |last - first|)."""
    pts = robot.joint_trajectory.points
    return sum(abs(b - a) for a, b in zip(pts[0].positions, pts[-1].positions, strict=True))


def follow_plan(plan: PlanPublic, trajectories: TrajectoriesPublic
                ) -> tuple[dict[str, Servo], dict[str, RobotColumns], Followed]:
    """Each robot's MJCF found by its plan joints, standing at its first point, then every step followed."""
    columns = robot_columns(plan, trajectories)
    servos = {}
    for r in trajectories.steps[0].robots:
        q = np.array([p.positions for s in trajectories.steps for x in s.robots if x.robot == r.robot
                      for p in x.joint_trajectory.points])
        servos[r.robot] = load(columns[r.robot].joints, q[0], q.min(axis=0), q.max(axis=0))
    return servos, columns, {s.step: follow_step(servos, s.robots) for s in trajectories.steps}


def unit(servo: Servo, joint: int) -> str:
    return "m" if servo.prismatic[joint] else "rad"


def print_step(robot: RobotTrajectoryPublic, servo: Servo, followed: StepFollowed) -> None:
    jt = robot.joint_trajectory
    print(f"  {robot.robot} {robot.action}: JointTrajectory of {len(jt.points)} points, "
          f"joints {', '.join(jt.joint_names)}")
    for i in sorted({0, len(jt.points) // 2, len(jt.points) - 1})[:SHOWN_POINTS]:
        p = jt.points[i]
        qd = f"  qd=[{', '.join(f'{v:+.3f}' for v in p.velocities)}]" if p.velocities else ""
        print(f"    t={seconds(p.time_from_start):6.2f} s  q=[{', '.join(f'{v:+.3f}' for v in p.positions)}]" + qd)
    for e in robot.grasp_events:
        what = "grasps" if e.grasp else "releases"
        print(f"    at t={seconds(e.time_from_start):.2f} s {robot.robot} {what} {e.obj}")
    tr = followed.tracking()
    u = unit(servo, tr.joint)
    print(f"    followed: tracking error max {tr.max:.4f} {u}, RMS {tr.rms:.4f} {u} ({jt.joint_names[tr.joint]}, the "
          f"worst of {len(jt.joint_names)} joints)")
    result = followed.result(jt.joint_names)
    print(f"    FollowJointTrajectory: {result.code} ({result.message})")


def print_summary(trajectories: TrajectoriesPublic, servos: dict[str, Servo], followed: Followed,
                  wall_s: float) -> bool:
    """The worst tracking error and the goals met; whether every goal was."""
    runs = [(s.step, r, followed[s.step][r.robot]) for s in trajectories.steps for r in s.robots]
    step, robot, worst = max(runs, key=lambda x: x[2].tracking().max)
    tr = worst.tracking()
    simulated = sum(next(iter(x.values())).duration_s for x in followed.values())
    models = ", ".join(f"{name} {s.scene.parent.name}" for name, s in servos.items())
    print(f"followed {len(followed)} steps in MuJoCo ({models}; {simulated:.1f} s simulated in {wall_s:.1f} s): "
          f"worst tracking error {tr.max:.4f} "
          f"{unit(servos[robot.robot], tr.joint)}, {robot.robot} {robot.joint_trajectory.joint_names[tr.joint]} in "
          f"step {step + 1}")
    met = sum(f.result(r.joint_trajectory.joint_names).code == "SUCCESSFUL" for _, r, f in runs)
    print(f"FollowJointTrajectory goals met: {met} of {len(runs)} (robot and step)")
    return met == len(runs)


def print_verdict(verdict: ValidationPublic) -> bool:
    print(f"validator on the plan as followed (validation {verdict.id}): {verdict.status}, valid {verdict.valid}, "
          f"success {verdict.success}, {verdict.steps_checked} steps checked, "
          f"reasons: {'none' if not verdict.reasons else len(verdict.reasons)}")
    if verdict.error:
        print(f"  the validation failed: {verdict.error}")
    for r in verdict.reasons:
        print(f"  step {r.step} ({r.kind}{', ' + r.robot if r.robot else ''}{', ' + r.object if r.object else ''}): "
              f"{r.message}")
    return bool(verdict.valid and verdict.success)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", required=True)
    ap.add_argument("--key", required=True)
    ap.add_argument("--family", default=None, help="default: the first family the service has registered")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--task", default=None, help="follow a task that has run (its id) instead of posting one")
    ap.add_argument("--plot", type=Path, default=None, help="PNG of one robot's commanded and followed joints")
    ap.add_argument("--step", type=int, default=1, help="the step to plot (1-based)")
    ap.add_argument("--robot", default=None, help="the robot to plot; default: the one that moves most in the step")
    args = ap.parse_args(argv)
    with MeCoClient(args.url, args.key) as client:
        family = args.family or sorted(client.info()["k"])[0]
        failed = False
        try:
            task = client.get(args.task) if args.task else client.run({"family": family, "scene_seed": args.seed})
            family = task.family
            m = task.metrics
            print(f"task {task.id}: {task.status}, source {task.source}, {len(task.plan.steps) if task.plan else 0} "
                  f"steps, planning {m.planning_time_s:.2f} s, {m.llm_calls} LLM calls" if m else
                  f"task {task.id}: {task.status}")
            if task.status != "succeeded":  # why, and what ran before it failed (to look at, not to run)
                failed = True
                print(f"the task failed ({task.error.code}): {task.error.message}" if task.error else
                      "the task failed", file=sys.stderr)
                if not task.plan or not task.plan.steps:
                    print("no step ran before it failed: nothing to follow or plot", file=sys.stderr)
                    return 1
            trajectories = client.trajectories(task.id, partial=failed)
        except APIError as e:
            print(f"the service refused the task: {e}", file=sys.stderr)
            return 1
        plan = task.plan
        if plan is None:  # not reached: the service exports the trajectories of a task with a plan only (409)
            print(f"task {task.id} has no plan: nothing to follow or plot", file=sys.stderr)
            return 1
        wall = time.perf_counter()
        servos, columns, followed = follow_plan(plan, trajectories)
        wall = time.perf_counter() - wall
        for step in trajectories.steps:
            print(f"step {step.step + 1}: {step.duration_s:.2f} s")
            for robot in step.robots:
                print_step(robot, servos[robot.robot], followed[step.step][robot.robot])
        goals_met = print_summary(trajectories, servos, followed, wall)
        try:
            scene = task.spec if args.task else {"family": family, "scene_seed": args.seed}
            verdict = None if failed else client.validate(scene,
                                                          plan=followed_plan(plan, columns, followed))
        except APIError as e:
            print(f"the validator refused the plan as followed: {e}", file=sys.stderr)
            return 1
    succeeded = print_verdict(verdict) if verdict is not None else False
    if args.plot:
        step = trajectories.steps[min(max(args.step, 1), len(trajectories.steps)) - 1]
        robot = next((r for r in step.robots if r.robot == args.robot), None) or max(step.robots, key=travel)
        title = (f"task {task.id[:8]}{' (failed)' if failed else ''} step {step.step + 1}: {robot.robot} "
                 f"{robot.action.split(' PATH')[0]}, followed in MuJoCo ({servos[robot.robot].scene.parent.name})")
        plot(title, robot, followed[step.step][robot.robot], args.plot)
        print(f"plot of {robot.robot} in step {step.step + 1}: {args.plot}")
    return 0 if goals_met and succeeded else 1


if __name__ == "__main__":
    sys.exit(main())
