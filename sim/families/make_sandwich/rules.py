"""Make Sandwich's rules: where a food is grasped, a PICK or PUT expanded into the arm's phases, and the task
checks in RoCoBench's words (facts 4.5)."""

from __future__ import annotations

import math

from sim.families.common import hand_rules, top_grasp_quats
from sim.families.family import Phase, Target
from sim.families.make_sandwich.layout import (
    BOARD,
    BOARD_SITE,
    BOARD_SUPPORT_RADIUS,
    BOARD_TOP,
    DROP,
    FOODS,
    GRASP_LIFT,
    HALF,
    HOVER_PICK,
    HOVER_PUT,
    SYMMETRY,
    TABLE,
    is_stacked,
    recipe_of,
    table_spot,
    top_of,
)
from sim.geometry import yaw_from_quat
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState


def grasp_point(state: SceneState, obj: str) -> Point:
    """The centre of the food's top face, the palm or suction disk GRASP_LIFT above it."""
    o = state.objects[obj]
    return (float(o.position[0]), float(o.position[1]), top_of(o, obj) + GRASP_LIFT)


def expand(state: SceneState, agent: str, action: Action) -> list[Phase]:
    """PICK: hover, descend, weld, home. PUT: hover over the support, descend to DROP above it, let go, home."""
    cur = state.ee[agent][1]
    if action.verb == "PICK" and action.obj in FOODS:
        o = state.objects[action.obj]
        quats = top_grasp_quats(yaw_from_quat(o.quat), SYMMETRY[action.obj], cur)
        x, y, z = grasp_point(state, action.obj)
        return [Phase(Target((x, y, z + HOVER_PICK), quats)), Phase(Target((x, y, z), quats), grasp=action.obj),
                Phase(home=True)]
    if action.verb == "PUT" and action.obj in FOODS and action.target in (BOARD, TABLE, *FOODS):
        if action.target == BOARD:
            x, y, top, yaw = BOARD_SITE[0], BOARD_SITE[1], BOARD_TOP, 0.0
        elif action.target == TABLE:
            x, y, top = table_spot(state, agent)
            yaw = 0.0
        else:
            o = state.objects[action.target]
            x, y, top, yaw = float(o.position[0]), float(o.position[1]), top_of(o, action.target), \
                yaw_from_quat(o.quat)
        quats = top_grasp_quats(yaw, SYMMETRY[action.obj], cur)
        z = top + 2 * HALF[action.obj][2] + GRASP_LIFT + DROP
        return [Phase(Target((x, y, z + HOVER_PUT), quats)), Phase(Target((x, y, z), quats), release=action.obj),
                Phase(home=True)]
    return []


def rule_violations(state: SceneState, step: Step) -> list[str]:
    """Facts 4.5's task checks, then the hands' rules."""
    recipe = recipe_of(state.constraints)
    out = []
    puts = [a for a, act in step.actions.items() if act.verb == "PUT"]
    for agent, act in step.actions.items():
        if act.verb not in ("PICK", "PUT", WAIT):
            out.append(f"{agent}'s ACTION is not valid, only PICK, PUT and WAIT are allowed")
        elif act.verb == "PICK" and act.obj in FOODS and is_stacked(state, act.obj):
            out.append(f"{agent} can't PICK {act.obj}, it is already stacked")
        elif act.verb == "PUT":
            out += _put_violations(state, agent, act, recipe)
    if len(puts) > 1:
        out.append("only one robot can PUT at a time")
    out += hand_rules(state, step, FOODS)
    return out


def _put_violations(state: SceneState, agent: str, act: Action, recipe: tuple[str, ...]) -> list[str]:
    if act.obj not in FOODS:
        return [f"{agent}'s ACTION is invalid, {act.obj} does not exist in the environment"]
    out = []
    if state.held.get(agent) != act.obj:
        out.append(f"{agent} can't PUT {act.obj}, robot {agent} is not in contact with it")
    if act.target == TABLE:
        return out
    if act.target not in (BOARD, *FOODS):
        return out + [f"{agent}'s ACTION is invalid, target {act.target} not found"]
    if act.obj not in recipe:
        return out + [f"{act.obj} is not in the recipe, it can only be PUT on table"]
    i = recipe.index(act.obj)
    support = BOARD if i == 0 else recipe[i - 1]
    if act.target != support:
        out.append(f"recipe says {act.obj} must be put on {support}")
    elif support != BOARD:
        p = state.objects[support].position
        if math.hypot(p[0] - BOARD_SITE[0], p[1] - BOARD_SITE[1]) > BOARD_SUPPORT_RADIUS:
            out.append(f"{support} is not on {BOARD}")
    return out
