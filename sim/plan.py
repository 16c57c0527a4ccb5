"""The plan model: steps of per-robot actions, their end-effector waypoints and, once planned, one joint
trajectory for all robots."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

Point = tuple[float, float, float]

WAIT = "WAIT"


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
                   tuple(tuple(float(v) for v in p) for p in path) if path is not None else None)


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
    """One joint trajectory for all robots: `q[i]` is reached at `t[i]` [s]; columns follow `joint_names`."""

    joint_names: list[str]
    t: np.ndarray  # (N,)
    q: np.ndarray  # (N, n)
    events: list[GraspEvent] = field(default_factory=list)
    phases: list[PhaseMark] = field(default_factory=list)

    def phase_slices(self) -> list[slice]:
        """The points of each phase, each starting at the point where the previous one ended."""
        out, start = [], 0
        for mark in self.phases:
            out.append(slice(start, mark.end + 1))
            start = mark.end
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "joint_names": list(self.joint_names),
            "points": [{"t": round(float(t), 4), "q": [round(float(v), 6) for v in q]}
                       for t, q in zip(self.t, self.q, strict=True)],
            "events": [{"index": e.index, "agent": e.agent, "obj": e.obj, "grasp": e.grasp} for e in self.events],
            "phases": [{"end": p.end, "goals": {a: [round(v, 6) for v in g] for a, g in p.goals.items()}}
                       for p in self.phases],
        }

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> Trajectory:
        points = raw["points"]
        return cls(list(raw["joint_names"]), np.array([p["t"] for p in points], dtype=float),
                   np.array([p["q"] for p in points], dtype=float).reshape(len(points), len(raw["joint_names"])),
                   [GraspEvent(**e) for e in raw.get("events", [])],
                   [PhaseMark(p["end"], {a: tuple(g) for a, g in p["goals"].items()}) for p in raw.get("phases", [])])


@dataclass
class Step:
    """What every robot does in one round; robots without an action WAIT."""

    actions: dict[str, Action]
    waypoints: dict[str, list[Point]] = field(default_factory=dict)
    trajectory: Trajectory | None = None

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
