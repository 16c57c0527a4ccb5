"""A step's trajectories followed as FollowJointTrajectory action servers follow their goals: each robot's set
point every physics step (cubic Hermite through the points' positions and velocities, or linear where they have
none), then the last point held until the joints are within goal_tolerance, for at most goal_time_tolerance.
A step is cut at its grasps and releases into one goal per piece, as a pick-and-place controller sends them: the
gripper (another action, not simulated here) acts once the robots have arrived, as the twin holds there too. The
robots of a step go together: the next piece begins once the slowest has arrived."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from clients.examples.servo import Servo
from service.public import DurationPublic, JointTolerancePublic, RobotTrajectoryPublic


def seconds(d: DurationPublic) -> float:
    return d.sec + d.nanosec * 1e-9


def _limits(tolerances: list[JointTolerancePublic], joints: list[str], field: str) -> np.ndarray:
    """Per joint in `joints` order; 0 (the controller's default: this one has none) and -1 (erased): unchecked."""
    given = {t.name: getattr(t, field) for t in tolerances}
    return np.array([given[j] if given.get(j, 0) > 0 else math.inf for j in joints])


@dataclass(frozen=True)
class Goal:
    """What a FollowJointTrajectory goal asks of one robot, as arrays in its joints' order."""

    times: np.ndarray  # (P,) time_from_start of each point [s]
    q: np.ndarray  # (P, J) [rad or m]
    qd: np.ndarray | None  # (P, J) [rad/s or m/s]; None: the plan has no velocities
    path_q: np.ndarray  # (J,) [rad or m]
    path_qd: np.ndarray  # (J,) [rad/s or m/s]
    goal_q: np.ndarray
    goal_qd: np.ndarray
    goal_time_s: float

    @classmethod
    def of(cls, robot: RobotTrajectoryPublic) -> Goal:
        jt, names = robot.joint_trajectory, robot.joint_trajectory.joint_names
        qd = np.array([p.velocities for p in jt.points]) if jt.points[0].velocities else None
        return cls(np.array([seconds(p.time_from_start) for p in jt.points]),
                   np.array([p.positions for p in jt.points]), qd,
                   _limits(robot.path_tolerance, names, "position"), _limits(robot.path_tolerance, names, "velocity"),
                   _limits(robot.goal_tolerance, names, "position"), _limits(robot.goal_tolerance, names, "velocity"),
                   seconds(robot.goal_time_tolerance))

    def piece(self, first: int, last: int) -> Goal:
        """The goal of points first..last, their times from the piece's start."""
        qd = None if self.qd is None else self.qd[first:last + 1]
        return Goal(self.times[first:last + 1] - self.times[first], self.q[first:last + 1], qd, self.path_q,
                    self.path_qd, self.goal_q, self.goal_qd, self.goal_time_s)

    def desired(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Positions and velocities the trajectory asks at times `t` (held at its last point after its end)."""
        seg = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        h = (self.times[seg + 1] - self.times[seg])[:, None]
        s = np.clip((t[:, None] - self.times[seg, None]) / h, 0.0, 1.0)
        a, b = self.q[seg], self.q[seg + 1]
        if self.qd is None:
            return a + (b - a) * s, np.where(s < 1.0, (b - a) / h, 0.0)
        va, vb = self.qd[seg] * h, self.qd[seg + 1] * h
        q = (2 * s**3 - 3 * s**2 + 1) * a + (s**3 - 2 * s**2 + s) * va + (-2 * s**3 + 3 * s**2) * b + (s**3 - s**2) * vb
        qd = ((6 * s**2 - 6 * s) * a + (3 * s**2 - 4 * s + 1) * va + (-6 * s**2 + 6 * s) * b
              + (3 * s**2 - 2 * s) * vb) / h
        return q, qd

    def arrived(self, q: np.ndarray, qd: np.ndarray) -> bool:
        end_qd = self.qd[-1] if self.qd is not None else 0.0
        return bool(np.all(np.abs(q - self.q[-1]) <= self.goal_q) and np.all(np.abs(qd - end_qd) <= self.goal_qd))


@dataclass
class Followed:
    """One robot through one goal: the physics grid from the goal's start, what was asked and what it did."""

    goal: Goal
    t: np.ndarray  # (N,) [s]
    q_cmd: np.ndarray  # (N, J) the trajectory (not the servo's set point, which leads it)
    qd_cmd: np.ndarray
    q: np.ndarray  # (N, J) the joints as they moved
    qd: np.ndarray
    end: int  # grid index of the trajectory's last point; after it the robot holds that point
    arrived_s: float | None = None  # after the last point, when it came within goal_tolerance; None: not in time

    def at(self, times: np.ndarray) -> np.ndarray:
        """(len(times), J) the joints at `times`, interpolated between physics steps."""
        return np.stack([np.interp(times, self.t, self.q[:, j]) for j in range(self.q.shape[1])], axis=1)


class Tracking(NamedTuple):
    """The tracking error of a robot's worst joint over a step's trajectory."""

    joint: int
    max: float  # [rad or m]
    rms: float


class GoalResult(NamedTuple):
    """control_msgs/FollowJointTrajectory's result: error code name and error string."""

    code: str  # SUCCESSFUL, PATH_TOLERANCE_VIOLATED or GOAL_TOLERANCE_VIOLATED
    message: str


def _result(f: Followed, joint_names: list[str]) -> GoalResult:
    """Every joint within path_tolerance along the trajectory, then within goal_tolerance by goal_time_tolerance."""
    g = f.goal
    for what, err, limit in (("position", f.q - f.q_cmd, g.path_q), ("velocity", f.qd - f.qd_cmd, g.path_qd)):
        over = np.abs(err[:f.end + 1]) > limit
        if over.any():
            k, j = (int(i[0]) for i in np.nonzero(over))
            return GoalResult("PATH_TOLERANCE_VIOLATED", f"{joint_names[j]} {what} off by {abs(err[k, j]):.4f} at "
                                                         f"t={f.t[k]:.3f} s (path_tolerance {limit[j]:g})")
    if f.arrived_s is None:
        return GoalResult("GOAL_TOLERANCE_VIOLATED", f"not within goal_tolerance {g.goal_time_s:g} s after the end")
    return GoalResult("SUCCESSFUL", f"within goal_tolerance {f.arrived_s:.3f} s after the last point")


@dataclass
class StepFollowed:
    """One robot through one step: its pieces (one FollowJointTrajectory goal each) and when each began."""

    pieces: list[Followed]
    starts: list[float]  # [s] from the step's start, the holds between pieces included

    @property
    def duration_s(self) -> float:
        """The step as followed: its trajectory and the holds at its cuts."""
        return self.starts[-1] + float(self.pieces[-1].t[-1])

    def tracking(self) -> Tracking:
        error = np.concatenate([np.abs(f.q - f.q_cmd)[:f.end + 1] for f in self.pieces])
        worst = int(np.argmax(error.max(axis=0)))
        return Tracking(worst, float(error[:, worst].max()), float(np.sqrt(np.mean(error[:, worst] ** 2))))

    def result(self, joint_names: list[str]) -> GoalResult:
        """The first goal that failed, or how long the slowest took to arrive."""
        results = [_result(f, joint_names) for f in self.pieces]
        failed = next((n for n, r in enumerate(results) if r.code != "SUCCESSFUL"), None)
        if failed is not None:
            return GoalResult(results[failed].code, f"goal {failed + 1} of {len(results)}: {results[failed].message}")
        slowest = max(f.arrived_s for f in self.pieces if f.arrived_s is not None)  # all are: every goal met
        goals = "1 goal, within goal_tolerance" if len(results) == 1 else \
            f"{len(results)} goals, each within goal_tolerance at most"
        return GoalResult("SUCCESSFUL", f"{goals} {slowest:.3f} s after its last point")

    def at_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(P,) and (P, J): each point at the time it was commanded (its time_from_start after its piece's goal
        began, the holds before it included) and the joints then; a cut's point (a grasp, the step's end) when its
        goal ended, where the gripper acts and the next piece begins."""
        t = [f.goal.times[:-1] + t0 for f, t0 in zip(self.pieces, self.starts, strict=True)]
        q = [f.at(f.goal.times[:-1]) for f in self.pieces]
        return (np.concatenate(t + [[self.duration_s]]),
                np.concatenate(q + [self.pieces[-1].q[-1:]]))

    def timeline(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Time from the step's start [s], the trajectory and the joints, (N,) and (N, J), the pieces joined."""
        return (np.concatenate([f.t + t0 for f, t0 in zip(self.pieces, self.starts, strict=True)]),
                np.concatenate([f.q_cmd for f in self.pieces]), np.concatenate([f.q for f in self.pieces]))


def _cuts(goals: dict[str, Goal], robots: list[RobotTrajectoryPublic]) -> list[int]:
    """The points a step is cut at: its first, every robot's grasps and releases, its last."""
    points = len(next(iter(goals.values())).times)
    out = {0, points - 1}
    for r in robots:
        times = goals[r.robot].times
        out |= {int(np.argmin(np.abs(times - seconds(e.time_from_start)))) for e in r.grasp_events}
    return sorted(out)


def follow_step(servos: dict[str, Servo], robots: list[RobotTrajectoryPublic]) -> dict[str, StepFollowed]:
    """Every robot of a step through its trajectory from where it stands, piece by piece; leave them holding."""
    goals = {r.robot: Goal.of(r) for r in robots}
    cuts = _cuts(goals, robots)
    out = {name: StepFollowed([], []) for name in goals}
    start = 0.0
    for first, last in zip(cuts[:-1], cuts[1:], strict=True):
        pieces = _follow(servos, {name: g.piece(first, last) for name, g in goals.items()})
        for name, f in pieces.items():
            out[name].pieces.append(f)
            out[name].starts.append(start)
        start += float(next(iter(pieces.values())).t[-1])
    return out


def _follow(servos: dict[str, Servo], goals: dict[str, Goal]) -> dict[str, Followed]:
    """Drive every robot through its goal in lockstep, then hold until all have arrived or the time is up."""
    dt = next(iter(servos.values())).model.opt.timestep
    duration = max(g.times[-1] for g in goals.values())
    end = math.ceil(duration / dt - 1e-9)
    hold = math.ceil(max(g.goal_time_s for g in goals.values()) / dt)
    t = np.arange(end + hold + 1) * dt
    out = {}
    for name, g in goals.items():
        q_cmd, qd_cmd = g.desired(t)
        out[name] = Followed(g, t, q_cmd, qd_cmd, np.zeros_like(q_cmd), np.zeros_like(q_cmd), end)
    set_points = {name: f.q_cmd + servos[name].lead * f.qd_cmd for name, f in out.items()}
    for k in range(len(t)):
        for name, f in out.items():
            f.q[k], f.qd[k] = servos[name].q, servos[name].qd
            late = float(t[k] - duration)
            waiting = k >= end and f.arrived_s is None and late <= f.goal.goal_time_s + 1e-9
            if waiting and f.goal.arrived(f.q[k], f.qd[k]):
                f.arrived_s = max(0.0, late)
        if k >= end and all(f.arrived_s is not None or t[k] - duration > f.goal.goal_time_s for f in out.values()):
            break
        for name, s in servos.items():
            s.step(set_points[name][min(k + 1, len(t) - 1)])
    for f in out.values():
        f.t, f.q_cmd, f.qd_cmd, f.q, f.qd = f.t[:k + 1], f.q_cmd[:k + 1], f.qd_cmd[:k + 1], f.q[:k + 1], f.qd[:k + 1]
    return out
