"""The plan as a controller followed it, in the form the service's validator reads (POST /v1/plans/validate):
the task's plan with each robot's followed joint positions at the commanded times, the same actions and grasps.
The export names joints as the robots' controllers do; the plan, as the twin does: the task's plan maps them."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from clients.examples.follow import StepFollowed
from service.public import PlanPublic, TrajectoriesPublic, TrajectoryPublic


class RobotColumns(NamedTuple):
    """Where a robot's exported joints are in the plan's trajectories."""

    columns: list[int]  # the plan's columns, in the export's joint order
    joints: list[str]  # the same joints as the plan names them, less the robot's prefix: its MJCF's names


def robot_columns(plan: PlanPublic, exported: TrajectoriesPublic) -> dict[str, RobotColumns]:
    """Per robot, the block of plan joints of one name prefix (e.g. "alice/") whose positions its export carries
    at every point of every step; blocks and robots come in one order, which settles two robots that stand alike."""
    names = next(s.trajectory.joint_names for s in plan.steps if s.trajectory is not None)
    blocks: dict[str, list[int]] = {}
    for c, name in enumerate(names):
        blocks.setdefault(name.split("/", 1)[0], []).append(c)
    planned = np.concatenate([[p.q for p in _trajectory(plan, s.step).points] for s in exported.steps])
    out: dict[str, RobotColumns] = {}
    for robot in exported.steps[0].robots if exported.steps else []:
        carried = np.concatenate([[p.positions for p in r.joint_trajectory.points]
                                  for s in exported.steps for r in s.robots if r.robot == robot.robot])
        used = {c for rc in out.values() for c in rc.columns}
        cols = next((c for c in blocks.values() if not used & set(c) and len(c) == carried.shape[1]
                     and np.array_equal(planned[:, c], carried)), None)
        if cols is None:
            raise ValueError(f"no block of the plan's joints ({', '.join(names)}) carries {robot.robot}'s "
                             f"exported positions ({', '.join(robot.joint_trajectory.joint_names)})")
        out[robot.robot] = RobotColumns(cols, [names[c].split("/", 1)[1] for c in cols])
    return out


def _trajectory(plan: PlanPublic, step: int) -> TrajectoryPublic:
    """The plan's trajectory of a step the export has (an exported step is one with a trajectory)."""
    trajectory = plan.steps[step].trajectory
    if trajectory is None:
        raise ValueError(f"step {step + 1} of the plan has no trajectory, yet the export has the step")
    return trajectory


def followed_plan(plan: PlanPublic, columns: dict[str, RobotColumns],
                  followed: dict[int, dict[str, StepFollowed]]) -> dict[str, Any]:
    """The plan with the followed robots' positions at the points' commanded times (a step's robots move together,
    so the times are theirs alike); `followed` by the plan's step index. Velocities are left out, so the validator
    derives them from the positions: a servo's speed changes up to a few per cent faster than the acceleration
    limit between two points, which stated velocities may not, while rates derived from positions may, by 5 %
    (sim/validate.py)."""
    steps = []
    for n, step in enumerate(plan.steps):
        out = step.model_dump(mode="json")
        if step.trajectory is not None and n in followed:
            q = np.array([p.q for p in step.trajectory.points])
            for robot, f in followed[n].items():
                t, q[:, columns[robot].columns] = f.at_points()
            out["trajectory"]["points"] = [{"t": round(float(ti), 6), "q": np.round(qi, 6).tolist()}
                                           for ti, qi in zip(t, q, strict=True)]
        steps.append(out)
    return {"steps": steps}
