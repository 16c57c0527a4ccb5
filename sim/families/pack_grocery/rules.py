"""Pack Grocery's rules: an action's phases, the broken rules of a step, and the success rule (every item packed)."""

from __future__ import annotations

import math

from sim.families.common import hand_rules, top_grasp_quats
from sim.families.family import Phase, Target
from sim.families.pack_grocery.layout import (
    BIN_CENTRE,
    ITEMS,
    PLACE_LIFT,
    SLOTS,
    SUCCESS_RADIUS,
    SYMMETRY,
    grasp_point,
    packed,
    slot_of,
)
from sim.geometry import quat_from_yaw, yaw_from_quat
from sim.plan import WAIT, Action, Step
from sim.state import SceneState


def expand(state: SceneState, agent: str, action: Action) -> list[Phase]:
    """A PICK: a top grasp of the item at any of its symmetric yaws; a PLACE: above its slot, then home."""
    path = tuple(action.path or ())
    if action.verb == "PICK" and action.obj in ITEMS:
        o = state.objects[action.obj]
        yaw = yaw_from_quat(o.quat)
        target = Target(grasp_point(state, action.obj),
                        top_grasp_quats(yaw, SYMMETRY[action.obj], state.ee[agent][1]))
        return [Phase(target, path, grasp=action.obj)]
    if action.verb == "PLACE" and action.target in SLOTS:
        x, y, z = SLOTS[action.target]
        yaw = 0.0 if agent == "Alice" else math.pi / 2
        quats = tuple(tuple(quat_from_yaw(yaw + k * math.pi)) for k in range(2))
        lift = PLACE_LIFT.get(action.obj, 0.0) if action.obj is not None else 0.0
        target = Target((x, y, z + lift), quats)
        return [Phase(target, path, release=action.obj), Phase(home=True)]
    return []


def rule_violations(state: SceneState, step: Step, known: tuple[str, ...]) -> list[str]:
    """Verbs, PATHs of one length, PLACEs into free slots, then the shared pick-and-place hand rules."""
    out = []
    lengths = set()
    slots_taken = {slot_of(state, i) for i in ITEMS if packed(state, i)}
    for agent, act in step.actions.items():
        if act.verb not in ("PICK", "PLACE", WAIT):
            out.append(f"{agent}'s ACTION is invalid, can only PICK or PLACE")
            continue
        if act.verb != WAIT and act.path is None:
            out.append(f"{agent}'s ACTION has no PATH")
        if act.path is not None:
            lengths.add(len(act.path))
        if act.verb == "PLACE":
            if act.target not in SLOTS:
                out.append(f"{agent}'s ACTION is invalid, target {act.target} not found")
            elif act.target in slots_taken:
                out.append(f"{agent}'s ACTION is invalid, {act.target} already holds an item")
    if len(lengths) > 1:
        out.append("Planned PATH must have exact same number of steps for all agents")
    out += hand_rules(state, step, known)
    return out


def success(state: SceneState) -> bool:
    """Every item packed."""
    return all(packed(state, i) for i in ITEMS)


def unmet(state: SceneState) -> list[str]:
    """A line per item not packed: held, or how far from the bin's centre it lies."""
    out = []
    for item in (i for i in ITEMS if not packed(state, i)):
        p = state.objects[item].position
        out.append(f"{item} is still held by {state.holder(item)}" if state.holder(item) is not None else
                   f"{item} is not in the bin: {math.hypot(p[0] - BIN_CENTRE[0], p[1] - BIN_CENTRE[1]):.2f} m "
                   f"from its centre, touching none of it (packed: in the bin, or within {SUCCESS_RADIUS} m)")
    return out
