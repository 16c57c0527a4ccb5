"""A robot controller's side of the service: post a task, wait for its validated plan, fetch it as one
trajectory_msgs/JointTrajectory per robot and step (what a ROS 2 joint trajectory controller takes), print each,
with grasps and releases as times, and plot one robot's joint positions and velocities over a step.

    python -m clients.examples.controller --url http://127.0.0.1:8000 --key meco_... --family pack_grocery \
        --seed 3 --plot var/controller.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from clients.sdk import APIError, MeCoClient  # noqa: E402
from service.public import DurationPublic, RobotTrajectoryPublic, TrajectoriesPublic  # noqa: E402

SHOWN_POINTS = 3  # per robot and step: the first, the middle and the last point


def seconds(d: DurationPublic) -> float:
    return d.sec + d.nanosec * 1e-9


def travel(robot: RobotTrajectoryPublic) -> float:
    """How far the robot's joints move in the step (sum over joints of |last - first|)."""
    pts = robot.joint_trajectory.points
    return sum(abs(b - a) for a, b in zip(pts[0].positions, pts[-1].positions, strict=True))


def plot(trajectories: TrajectoriesPublic, step: int, robot: RobotTrajectoryPublic, out: Path) -> None:
    """Positions and velocities of each of the robot's joints over the step, grasps and releases marked."""
    jt = robot.joint_trajectory
    t = [seconds(p.time_from_start) for p in jt.points]
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for j, name in enumerate(jt.joint_names):
        top.plot(t, [p.positions[j] for p in jt.points], label=name)
        if jt.points[0].velocities:
            bottom.plot(t, [p.velocities[j] for p in jt.points], label=name)
    for e in robot.grasp_events:
        for ax in (top, bottom):
            ax.axvline(seconds(e.time_from_start), color="k", ls=":", lw=1)
        top.annotate(f"{'grasp' if e.grasp else 'release'} {e.obj}", (seconds(e.time_from_start), top.get_ylim()[1]),
                     fontsize=8, va="top", rotation=90)
    top.set_ylabel("position [rad, m]")
    bottom.set_ylabel("velocity [rad/s, m/s]")
    bottom.set_xlabel("time from the step's start [s]")
    top.set_title(f"task {trajectories.task_id[:8]} step {step + 1}: {robot.robot} {robot.action.split(' PATH')[0]}")
    top.legend(fontsize=7, ncol=2, loc="best")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", required=True)
    ap.add_argument("--key", required=True)
    ap.add_argument("--family", default=None, help="default: the first family the service has registered")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--plot", type=Path, default=None, help="PNG of one robot's positions and velocities")
    ap.add_argument("--step", type=int, default=1, help="the step to plot (1-based)")
    ap.add_argument("--robot", default=None, help="the robot to plot; default: the one that moves most in the step")
    args = ap.parse_args(argv)
    with MeCoClient(args.url, args.key) as client:
        family = args.family or sorted(client.info()["k"])[0]
        try:
            task = client.run({"family": family, "scene_seed": args.seed})
            trajectories = client.trajectories(task.id) if task.status == "succeeded" else None
        except APIError as e:
            print(f"the service refused the task: {e}", file=sys.stderr)
            return 1
    m = task.metrics
    print(f"task {task.id}: {task.status}, source {task.source}, {len(task.plan.steps) if task.plan else 0} steps, "
          f"planning {m.planning_time_s:.2f} s, {m.llm_calls} LLM calls" if m else f"task {task.id}: {task.status}")
    for step in trajectories.steps if trajectories else []:
        print(f"step {step.step + 1}: {step.duration_s:.2f} s")
        for robot in step.robots:
            jt = robot.joint_trajectory
            print(f"  {robot.robot} {robot.action}: JointTrajectory of {len(jt.points)} points, "
                  f"joints {', '.join(jt.joint_names)}")
            for i in sorted({0, len(jt.points) // 2, len(jt.points) - 1})[:SHOWN_POINTS]:
                p = jt.points[i]
                qd = f"  qd=[{', '.join(f'{v:+.3f}' for v in p.velocities)}]" if p.velocities else ""
                print(f"    t={seconds(p.time_from_start):6.2f} s  q=[{', '.join(f'{v:+.3f}' for v in p.positions)}]"
                      + qd)
            for e in robot.grasp_events:
                print(f"    at t={seconds(e.time_from_start):.2f} s {robot.robot} "
                      f"{'grasps' if e.grasp else 'releases'} {e.obj}")
    if args.plot and trajectories and trajectories.steps:
        step = trajectories.steps[min(max(args.step, 1), len(trajectories.steps)) - 1]
        robot = next((r for r in step.robots if r.robot == args.robot), None) or max(step.robots, key=travel)
        plot(trajectories, step.step, robot, args.plot)
        print(f"plot of {robot.robot} in step {step.step + 1}: {args.plot}")
    return 0 if task.status == "succeeded" else 1


if __name__ == "__main__":
    sys.exit(main())
