"""Make Sandwich's prompt texts and scene text (facts 4.7): each food on a side, on the cutting_board or atop another
food, each gripper empty or holding one; an agent's partial view hides the foods on the other side. And its inverse,
what the stand-in plans from."""

from __future__ import annotations

import re

import numpy as np

from sim.families.family import PromptTexts
from sim.families.make_sandwich.layout import (
    BOARD,
    BOARD_SITE,
    BOARD_TOP,
    FOODS,
    HALF,
    LEFT,
    PANELS,
    RIGHT,
    SIDE,
    TABLE,
    recipe_of,
    recipe_text,
    side_of,
    support_of,
)
from sim.scene import TABLE_TOP_Z
from sim.state import ObjectState, SceneState

TEXTS = PromptTexts(
    task_context=(
        "[Task Description]\nTwo robots, Chad and Dave, make a sandwich together on a cutting_board in the "
        "middle of the table, stacking the foods in the order of the recipe, bottom first: the first item goes "
        "on the cutting_board, each next item on the one before it. Chad stands at the front and can only reach "
        "the right side of the table (x > 0) and the cutting_board; Dave stands at the back and can only reach "
        "the left side (x < 0) and the cutting_board. Only one robot can PUT in a round."),
    action_options=(
        "[Action Options]\n1) PICK <food>: pick a food from your side of the table, only when your gripper is "
        "empty; a food already on the cutting_board or on another food can't be picked.\n"
        "2) PUT <food> <target>: put the food you hold on a target: the cutting_board, another food, or table "
        "(a free place on your side).\n3) WAIT: do nothing this round.\n"
        "Only one robot can PUT in a round, and PICK and PUT can't be in one line."),
    output_example=(
        "NAME Chad ACTION PUT bread_slice1 cutting_board\nNAME Dave ACTION PICK tomato"),
    agent_goals={"Chad": "stack the foods on your side into the recipe, with Dave",
                 "Dave": "stack the foods on your side into the recipe, with Chad"},
    agent_note="You can only PICK foods on your side of the table; you see only those, and the cutting_board.",
)


def _food_line(state: SceneState, food: str, viewer: str | None) -> str | None:
    """Where the food is, as the viewer (None: the Central planner, who sees all) may see it."""
    holder = state.holder(food)
    if holder is not None:
        return f"{food} is held by {holder}"
    below = support_of(state, food)
    if below == BOARD:
        return f"{food} is on {BOARD}"
    if below is not None:
        return f"{food} is atop {below}"
    side = side_of(state, food)
    if viewer is None:
        return f"{food} is on {side} side"
    return f"{food} is on your side" if side == SIDE[viewer] else None


def describe(state: SceneState, agents: tuple[str, ...]) -> str:
    """The Central planner's [Scene description]: every food."""
    return _describe(state, agents, None)


def describe_for(state: SceneState, agents: tuple[str, ...], agent: str) -> str:
    """Facts 4.7: an agent sees only the foods on its side, on the board or the stack, and in the hands."""
    return _describe(state, agents, agent)


def _describe(state: SceneState, agents: tuple[str, ...], viewer: str | None) -> str:
    """The [Scene description]: the recipe, the foods (those the viewer sees), the grippers."""
    recipe = recipe_of(state.constraints)
    name = next((c.split(":")[0] for c in state.constraints if ":" in c), "bacon_sandwich")
    lines = ["[Scene description]", f"recipe: {recipe_text(name.removesuffix('_sandwich'), recipe)}"]
    if viewer is not None:
        lines.append(f"{viewer}'s side is the {SIDE[viewer]} side; foods on the other side are not shown")
    for food in FOODS:
        line = _food_line(state, food, viewer)
        if line:
            lines.append(line)
    for a in agents:
        held = state.held.get(a)
        lines.append(f"{a}'s gripper is {'holding ' + held if held else 'empty'}")
    return "\n".join(lines)


def parse_description(text: str, family: str, agents: tuple[str, ...]) -> SceneState:
    """Foods back at their side's middle, on the board (or stack, each atop the one it names) or in a hand;
    a partial view's unseen foods lie on the other side. End effectors come back at the origin."""
    constraints: tuple[str, ...] = ()
    viewer = None
    where: dict[str, tuple[str, str]] = {}
    held: dict[str, str | None] = {}
    names = set(agents)
    for line in text.splitlines():
        line = line.strip()
        if line.startswith("recipe: "):
            constraints = (line.removeprefix("recipe: "),)
        elif m := re.match(r"^(\w+)'s side is the (left|right) side", line):
            viewer = m.group(1)
        elif m := re.match(r"^(\w+) is (held by|on|atop) (\w+)(?: side)?$", line):
            if m.group(1) in FOODS:
                where[m.group(1)] = (m.group(2), m.group(3))
        elif m := re.match(r"^(\w+)'s gripper is (empty|holding (\w+))$", line):
            if m.group(1) in names:
                held[m.group(1)] = m.group(3)
    if not constraints or any(a not in held for a in names):
        raise ValueError(f"scene description of {family} lacks the recipe or a robot's gripper")
    other = {"left": "right", "right": "left"}
    for food in FOODS:
        if food not in where:
            if viewer is None:
                raise ValueError(f"scene description of {family} lacks {food}")
            where[food] = ("on", other[SIDE[viewer]])
        elif where[food] == ("on", "your"):
            where[food] = ("on", SIDE[viewer] if viewer else "left")
    objects = _rebuild(where)
    ee = {a: (np.zeros(3), np.array([1.0, 0, 0, 0])) for a in names}
    return SceneState(objects, {a: held[a] for a in agents}, ee, constraints=constraints)


def _rebuild(where: dict[str, tuple[str, str]]) -> dict[str, ObjectState]:
    """Object states from the scene text's relations: the board and stack at the board's site, each side's
    foods spread over its panels, held foods above the table."""
    identity = np.array([1.0, 0, 0, 0])
    out: dict[str, ObjectState] = {}
    spots = {"left": iter(LEFT), "right": iter(RIGHT)}
    pending = dict(where)
    while pending:
        blocked = all(rel == "atop" and what in pending for rel, what in pending.values())
        for food, (rel, what) in list(pending.items()):
            if rel == "atop" and what in pending and not blocked:
                continue
            if rel == "held by":
                out[food] = ObjectState(np.array([0.0, 0.5, 0.6]), identity, frozenset())
            elif rel == "on" and what == BOARD:
                out[food] = ObjectState(np.array([*BOARD_SITE, BOARD_TOP + HALF[food][2]]), identity,
                                        frozenset({BOARD}))
            elif rel == "atop" and what in out and not blocked:
                z = float(out[what].position[2]) + HALF[what][2] + HALF[food][2]
                out[food] = ObjectState(np.array([*BOARD_SITE, z]), identity, frozenset({what}))
            else:
                x, y = PANELS[next(spots.get(what, spots["left"]))]
                out[food] = ObjectState(np.array([x, y, TABLE_TOP_Z + HALF[food][2]]), identity,
                                        frozenset({TABLE}))
            del pending[food]
    return {f: out[f] for f in FOODS}
