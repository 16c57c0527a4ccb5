"""The plan model: steps of per-robot actions, their end-effector waypoints and, once planned, one joint
trajectory for all robots."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

Point = tuple[float, float, float]

WAIT = "WAIT"
T_DECIMALS = 6  # a trajectory point's time as plans carry it [s]: microseconds, so that rates derive from it


@dataclass(frozen=True)
class Action:
    """One robot's action in one step, e.g. PICK blue_square PLACE panel2, PLACE apple bin_front_left, WAIT."""

    verb: str
    obj: str | None = None
    target: str | None = None
    path: tuple[Point, ...] | None = None

    def text(self) -> str:
        """The action in RoCoBench's line grammar (the text after ACTION)."""
        if self.verb == "PICK" and self.target:
            words = [f"PICK {self.obj} PLACE {self.target}"]
        else:
            words = [w for w in (self.verb, self.obj, self.target) if w]
        if self.path is not None:
            words.append("PATH [" + ", ".join(f"({x:.2f}, {y:.2f}, {z:.2f})" for x, y, z in self.path) + "]")
        return " ".join(words)

    def as_written(self) -> Action:
        """The action as its text says it (a PATH's points to the centimetre): what a served plan carries."""
        if self.path is None:
            return self
        return Action(self.verb, self.obj, self.target,
                      tuple((float(f"{x:.2f}"), float(f"{y:.2f}"), float(f"{z:.2f}")) for x, y, z in self.path))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"verb": self.verb, "text": self.text()}
        if self.obj:
            out["obj"] = self.obj
        if self.target:
            out["target"] = self.target
        if self.path is not None:
            out["path"] = [list(p) for p in self.path]
        return out

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> Action:
        path = raw.get("path")
        return cls(raw["verb"], raw.get("obj"), raw.get("target"),
                   tuple((float(x), float(y), float(z)) for x, y, z in path) if path is not None else None)


@dataclass(frozen=True)
class GraspEvent:
    """A weld switched on (grasp) or off (release) once the trajectory reaches point `index`."""

    index: int
    agent: str
    obj: str
    grasp: bool


@dataclass(frozen=True)
class PhaseMark:
    """Where one phase of a step ends in its trajectory, and the end-effector goal pose
    (x, y, z, qw, qx, qy, qz) of every robot that had a target in it: what the S-Planner compares."""

    end: int
    goals: dict[str, tuple[float, ...]]


@dataclass
class Trajectory:
    """One joint trajectory for all robots: `q[i]` is reached at `t[i]` [s] with velocity `qd[i]` and
    acceleration `qdd[i]`; columns follow `joint_names`. A trajectory without velocities (the former constant
    timing, or a plan stored before 0.2) is piecewise linear between its points."""

    joint_names: list[str]
    t: np.ndarray  # (N,)
    q: np.ndarray  # (N, n)
    events: list[GraspEvent] = field(default_factory=list)
    phases: list[PhaseMark] = field(default_factory=list)
    qd: np.ndarray | None = None  # (N, n) [rad/s, m/s]
    qdd: np.ndarray | None = None  # (N, n) [rad/s^2, m/s^2]

    def phase_slices(self) -> list[slice]:
        """The points of each phase, each starting at the point where the previous one ended."""
        out, start = [], 0
        for mark in self.phases:
            out.append(slice(start, mark.end + 1))
            start = mark.end
        return out

    def as_served(self) -> Trajectory:
        """The trajectory as plans carry it (positions, velocities and times rounded as in to_dict): what the twin
        executes, so that a served plan replays exactly as it ran."""
        return Trajectory.from_dict(self.to_dict())

    def to_dict(self) -> dict[str, Any]:
        if self.qd is not None and self.qdd is None:
            raise TypeError("a trajectory with velocities needs its accelerations")
        points = []
        for i, (t, q) in enumerate(zip(self.t, self.q, strict=True)):
            point: dict[str, Any] = {"t": round(float(t), T_DECIMALS), "q": [round(float(v), 6) for v in q]}
            if self.qd is not None and self.qdd is not None:
                point["qd"] = [round(float(v), 6) for v in self.qd[i]]
                point["qdd"] = [round(float(v), 5) for v in self.qdd[i]]
            points.append(point)
        return {
            "joint_names": list(self.joint_names),
            "points": points,
            "events": [{"index": e.index, "agent": e.agent, "obj": e.obj, "grasp": e.grasp} for e in self.events],
            "phases": [{"end": p.end, "goals": {a: [round(v, 6) for v in g] for a, g in p.goals.items()}}
                       for p in self.phases],
        }

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> Trajectory:
        points = raw["points"]
        shape = (len(points), len(raw["joint_names"]))

        def column(key: str) -> np.ndarray | None:
            if not points or any(p.get(key) is None for p in points):
                return None
            return np.array([p[key] for p in points], dtype=float).reshape(shape)

        return cls(list(raw["joint_names"]), np.array([p["t"] for p in points], dtype=float),
                   np.array([p["q"] for p in points], dtype=float).reshape(shape),
                   [GraspEvent(**e) for e in raw.get("events", [])],
                   [PhaseMark(p["end"], {a: tuple(g) for a, g in p["goals"].items()}) for p in raw.get("phases", [])],
                   column("qd"), column("qdd"))


@dataclass
class Step:
    """What every robot does in one round; robots without an action WAIT."""

    actions: dict[str, Action]
    waypoints: dict[str, list[Point]] = field(default_factory=dict)
    trajectory: Trajectory | None = None

    def as_served(self) -> Step:
        """The step as a controller holds it: its actions as written, its trajectory as carried."""
        return Step({a: act.as_written() for a, act in self.actions.items()}, dict(self.waypoints),
                    self.trajectory.as_served() if self.trajectory is not None else None)

    def lines(self) -> list[str]:
        return [f"NAME {agent} ACTION {action.text()}" for agent, action in self.actions.items()]

    def to_dict(self) -> dict[str, Any]:
        return {
            "actions": {a: act.to_dict() for a, act in self.actions.items()},
            "waypoints": {a: [list(p) for p in pts] for a, pts in self.waypoints.items()},
            "trajectory": self.trajectory.to_dict() if self.trajectory is not None else None,
        }

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> Step:
        traj = raw.get("trajectory")
        return cls({a: Action.from_dict(v) for a, v in raw["actions"].items()},
                   {a: [tuple(p) for p in pts] for a, pts in raw.get("waypoints", {}).items()},
                   Trajectory.from_dict(traj) if traj else None)


@dataclass
class Plan:
    steps: list[Step] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"steps": [s.to_dict() for s in self.steps]}

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> Plan:
        return cls([Step.from_dict(s) for s in raw["steps"]])


def public_step(raw: dict[str, Any]) -> dict[str, Any]:
    """A stored step (Step.to_dict) as a controller holds it: each robot's action as its text, the waypoints, the
    trajectory's joint names, points and grasp events. What a plan means is what this form says: the engine
    checks a plan in it before serving it, and POST /v1/plans/validate reads it back."""
    traj = raw.get("trajectory")
    return {"actions": {a: Action.from_dict(act).text() for a, act in raw["actions"].items()},
            "waypoints": raw.get("waypoints", {}),
            "trajectory": None if traj is None else {k: traj[k] for k in ("joint_names", "points", "events")
                                                    if k in traj}}
