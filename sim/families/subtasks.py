"""What the reuse ratio alpha measures in a reference step (paper, section 3.2): per robot, the motion of the
step's first phase toward or from an object, and who holds what after the step. The defaults are Pack
Grocery's PICK / PLACE convention; a family with other verbs (PUT, OPEN, a rope held by two) says its own."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from sim.plan import Step
from sim.state import SceneState


@dataclass(frozen=True)
class Subtask:
    """One robot's measured motion. `reaching`: toward `obj` (back checking keeps the part before the current
    target x_c, no overshoot), else carrying it from the current start x_c (keeps the part after it, no
    backtracking). alpha = reusable horizontal length / |goal_xy - start_xy|, the start being the replayed
    path's first point when `start_xy` is None."""

    verb: str
    obj: str
    x_c: float  # [m]
    goal_xy: np.ndarray
    start_xy: np.ndarray | None
    reaching: bool
    grasps: bool  # the phase ends in a grasp of `obj`, so the robot may touch it


def phase_goals(step: Step) -> dict[str, tuple[float, ...]]:
    """The end-effector goal of each robot with a target in the step's first phase."""
    traj = step.trajectory
    return traj.phases[0].goals if traj is not None and traj.phases else {}


@dataclass(frozen=True)
class Measure:
    """What alpha measures of one robot in a reference step, whatever the scene: the motion toward `obj`
    (`reaching`, to where it lies) or carrying it from where it lies to `goal` (x, y). A worker keeps a cached
    reference's measures, so that a search bounds alpha without asking the family again."""

    verb: str
    obj: str
    reaching: bool
    grasps: bool
    goal: tuple[float, float] | None = None  # carrying: the phase goal


def pick_place_measures(step: Step) -> dict[str, Measure]:
    """PICK reaches its object; PLACE carries it to the phase goal."""
    goals = phase_goals(step)
    out = {}
    for a, act in step.actions.items():
        if act.verb not in ("PICK", "PLACE") or not act.obj or a not in goals:
            continue
        out[a] = (Measure("PICK", act.obj, True, True) if act.verb == "PICK"
                  else Measure("PLACE", act.obj, False, False, (float(goals[a][0]), float(goals[a][1]))))
    return out


def subtasks_of(measures: Mapping[str, Measure], state: SceneState) -> dict[str, Subtask]:
    """A step's measures on the state it starts from (an object the scene lacks is not measured)."""
    out = {}
    for a, m in measures.items():
        if m.obj not in state.objects:
            continue
        xy = state.objects[m.obj].position[:2]
        out[a] = Subtask(m.verb, m.obj, float(xy[0]), xy if m.reaching else np.array(m.goal),
                         None if m.reaching else xy, m.reaching, m.grasps)
    return out


def pick_place_held_after(step: Step, held: Mapping[str, str]) -> dict[str, str]:
    """A PICK without a target leaves its object held; every other action of a robot leaves its hand empty."""
    out = dict(held)
    for a, act in step.actions.items():
        if act.verb == "PICK" and act.target is None and act.obj:
            out[a] = act.obj
        elif act.obj:
            out.pop(a, None)
    return out
