"""Move Rope's rules: the task rules on a step, the success test and what is unmet, the expansion of PICK and PUT
into target poses, and the refusal of a scene with a hanging end."""

from __future__ import annotations

import math

import numpy as np

from sim.families.bodies import Quat
from sim.families.common import hand_rules
from sim.families.family import Phase, Target
from sim.families.move_rope.layout import ENDS, GROOVE_ENDS, HANGING_Z, SUCCESS_XY, grasp_point, put_point
from sim.families.subtasks import Measure, phase_goals
from sim.geometry import quat_from_yaw
from sim.plan import WAIT, Action, Step
from sim.state import SceneState


def refusal(state: SceneState) -> str | None:
    """An end hanging off the table (a scene moved from the sampler's, or submitted so) cannot be picked."""
    low = [f"{e} hangs off the table (z {state.objects[e].position[2]:.3f})" for e in ENDS
           if state.objects[e].position[2] < HANGING_Z]
    return "; ".join(low) or None


def grip_quats(state: SceneState, agent: str) -> tuple[Quat, ...]:
    """Pointing down, fingers across the rope's length (along x): yaw 0 or pi, the nearer first."""
    quats: list[Quat] = [tuple(quat_from_yaw(y)) for y in (0.0, math.pi)]
    cur = state.ee[agent][1]
    quats.sort(key=lambda q: -abs(float(np.dot(q, cur))))
    return tuple(quats)


def expand(state: SceneState, agent: str, action: Action) -> list[Phase]:
    """PICK: the end's grasp point, either grip yaw; PUT: its groove end's put point, let go, then home."""
    path = tuple(action.path or ())
    if action.verb == "PICK" and action.obj in ENDS:
        return [Phase(Target(grasp_point(state.objects[action.obj].position), grip_quats(state, agent)), path,
                      grasp=action.obj)]
    if action.verb == "PUT" and action.obj in ENDS and action.target in GROOVE_ENDS:
        return [Phase(Target(put_point(action.target)), path, release=action.obj), Phase(home=True)]
    return []


def rule_violations(state: SceneState, step: Step, n_agents: int) -> list[str]:
    """Only PICK and PUT, each with a PATH of one length for all, one groove end each, both robots acting alike."""
    out = []
    lengths = set()
    targets: dict[str, str] = {}
    for agent, act in step.actions.items():
        if act.verb not in ("PICK", "PUT"):
            out.append(f"{agent}'s ACTION is not supported, only PICK and PUT, and both robots act together")
            continue
        if act.path is None:
            out.append(f"{agent}'s ACTION has no PATH")
        else:
            lengths.add(len(act.path))
        if act.verb == "PUT":
            if act.target not in GROOVE_ENDS:
                out.append(f"{agent}'s ACTION is invalid, target {act.target} not found")
            elif act.target in targets:
                out.append(f"{agent} and {targets[act.target]} can't both PUT into {act.target}")
            else:
                targets[act.target] = agent
            if act.obj in ENDS and state.held.get(agent) != act.obj:
                out.append(f"{agent} can't PUT {act.obj}, robot {agent} is not in contact with it")
    verbs = {act.verb for act in step.actions.values()}
    if len(step.actions) == n_agents and len(verbs) > 1 and verbs <= {"PICK", "PUT", WAIT}:
        out.append("Alice and Bob must PICK the rope ends together and PUT them together")
    if len(lengths) > 1:
        out.append("Planned PATH must have exact same number of steps for all agents")
    out += hand_rules(state, step, ENDS)
    return out


def ends_placed(state: SceneState) -> bool:
    """Both ends within SUCCESS_XY (xy) of opposite groove ends, either way round."""
    a, b = (state.objects[e].position[:2] for e in ENDS)
    left, right = (np.array(GROOVE_ENDS[g][:2]) for g in GROOVE_ENDS)
    straight = np.linalg.norm(a - left) < SUCCESS_XY and np.linalg.norm(b - right) < SUCCESS_XY
    swapped = np.linalg.norm(a - right) < SUCCESS_XY and np.linalg.norm(b - left) < SUCCESS_XY
    return bool(straight or swapped)


def success(state: SceneState) -> bool:
    """Facts 3.6: both ends within 0.2 m (xy) of opposite groove ends, the rope on the groove floor (let go)."""
    free = all(state.holder(e) is None for e in ENDS)
    return free and ends_placed(state) and "groove_bottom" in state.objects["rope"].touching


def unmet(state: SceneState) -> list[str]:
    """What success still lacks, one line a condition."""
    out = [f"{e} is still held by {state.holder(e)}" for e in ENDS if state.holder(e) is not None]
    if not ends_placed(state):
        out.append(f"the rope's ends are not each within {SUCCESS_XY} m of a groove end")
    if "groove_bottom" not in state.objects["rope"].touching:
        out.append("the rope does not lie on the groove's floor")
    return out


def measures(step: Step) -> dict[str, Measure]:
    """PICK reaches an end; PUT carries it to the phase goal (both robots, one end each)."""
    goals = phase_goals(step)
    out = {}
    for a, act in step.actions.items():
        if act.obj not in ENDS or a not in goals:
            continue
        if act.verb == "PICK":
            out[a] = Measure("PICK", act.obj, True, True)
        elif act.verb == "PUT":
            out[a] = Measure("PUT", act.obj, False, False, (float(goals[a][0]), float(goals[a][1])))
    return out
