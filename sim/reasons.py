"""Validation reasons in RoCoBench's words (facts section 9), and the checks that need no kinematics:
task rules, reach, and the evenness of PATHs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.families.family import Family, Phase
from sim.plan import Point, Step
from sim.state import SceneState


@dataclass(frozen=True)
class Reason:
    """Why a step cannot run. `kind`: rule, reach, ik, collision, path, motion (planning); start, limits (a
    stored trajectory); grasp, physics (execution); scene (the scene itself)."""

    kind: str
    message: str
    agent: str | None = None
    where: str = "Goal Step"
    obj: str | None = None

    def text(self) -> str:
        if self.kind == "rule":
            return f"Task Constraints:\n faild, {self.message}"
        return f"- {self.where}:\n   - {self.message}"


def fmt(p: Point | np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.2f}" for v in p) + ")"


def rule_reasons(family: Family, state: SceneState, step: Step) -> list[Reason]:
    return [Reason("rule", msg) for msg in family.rule_violations(state, step)]


def reach_reasons(family: Family, phases: dict[str, list[Phase]]) -> list[Reason]:
    out = []
    for agent, plist in phases.items():
        spec = family.agent(agent)
        for phase in plist:
            points = [*phase.waypoints] + ([phase.target.position] if phase.target else [])
            bad = [p for p in points if not spec.reaches(p)]
            if bad:
                out.append(Reason("reach", f"Reachability failed: Out of reach: {agent} {fmt(bad[-1])}; ", agent))
                break
    return out


def evenness_reasons(family: Family, state: SceneState, phases: dict[str, list[Phase]]) -> list[Reason]:
    """Path mode: consecutive distances of [current ee, waypoints..., target] must have a small spread."""
    out = []
    for agent, plist in phases.items():
        for phase in plist:
            if not phase.waypoints or phase.target is None:
                continue
            pts = np.array([state.ee[agent][0], *phase.waypoints, phase.target.position])
            dists = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            std = float(np.std(dists))
            if std > family.evenness_threshold:
                mean = float(np.mean(dists))
                lines = [f"Distance between {fmt(pts[i])}-{fmt(pts[i + 1])} is {dists[i]:.2f}, "
                         f"{'too high' if dists[i] > mean else 'too low'}"
                         for i in range(len(dists)) if abs(dists[i] - mean) > family.evenness_threshold / 2]
                msg = (f"Path feedback: failed, You must make {agent}'s path more evenly spaced:\n"
                       + "".join(f"     {line}\n" for line in lines) + f"     Overall Distance std: {std:.2f}")
                out.append(Reason("path", msg, agent))
            break
    return out
