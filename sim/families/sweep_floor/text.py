"""Sweep Floor's prompt texts and scene description, and the parsing of that description (what the stand-in plans
from)."""

from __future__ import annotations

import math
import re

import numpy as np

from sim.families.common import POINT
from sim.families.family import PromptTexts
from sim.families.sweep_floor.layout import (
    ALICE_QUAT,
    BOB_QUAT,
    CUBES,
    IN_FRONT_DZ,
    PAN_ORIGIN_TCP,
    tool_site,
    where,
    world,
)
from sim.state import ObjectState, SceneState

CUBE_LINE = re.compile(rf"^(\w+_cube) is at {POINT}, (inside dustpan|inside trash_bin|on the table);$")
GRIPPER_LINE = re.compile(rf"^(Alice|Bob)'s gripper is at {POINT}, holding (dustpan|broom)")
TEXTS = PromptTexts(
    task_context=(
        "[Task Description]\nTwo robots, Alice and Bob, must sweep every cube on the table into the "
        "trash_bin. Alice holds a dustpan and Bob holds a broom. Alice moves the dustpan in front of a cube, "
        "Bob sweeps the cube into the dustpan while Alice waits, and once the cubes are in the dustpan Alice "
        "dumps them into the trash_bin."),
    action_options=(
        "[Action Options]\n1) MOVE <cube>: move your tool next to a cube: Alice puts the dustpan in front of "
        "it, Bob puts the broom behind it. Both robots should MOVE to the same cube.\n"
        "2) SWEEP <cube>: only Bob, only when both tools are at the cube: sweep it into the dustpan. Alice "
        "must WAIT while Bob SWEEPs.\n3) DUMP: only Alice, when the dustpan holds cubes: dump them into the "
        "trash_bin.\n4) WAIT: do nothing this round."),
    output_example=(
        "NAME Alice ACTION MOVE yellow_cube\nNAME Bob ACTION MOVE yellow_cube"),
    agent_goals={"Alice": "hold the dustpan in front of each cube, then dump the cubes into the trash_bin",
                 "Bob": "sweep each cube into the dustpan"},
    agent_note="Alice must WAIT while Bob SWEEPs.",
)


def describe(state: SceneState, agents: tuple[str, ...]) -> str:
    """Each cube where it lies, each gripper with its tool and the cubes in front of the tool (facts 6.7)."""
    lines = ["[Scene description]"]
    places = {c: where(state, c) for c in CUBES}
    for c in CUBES:
        p = state.objects[c].position
        text = {"dustpan": "inside dustpan", "trash_bin": "inside trash_bin"}.get(places[c], "on the table")
        lines.append(f"{c} is at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}), {text};")
    for agent in agents:
        p = state.ee[agent][0]
        line = f"{agent}'s gripper is at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}), holding {state.held.get(agent)}"
        site = tool_site(state, agent)
        for c in CUBES:
            q = state.objects[c].position
            if places[c] == "table" and abs(q[2] - site[2]) < IN_FRONT_DZ:
                line += f", in front of {c} with distance: {math.dist(site[:2], q[:2]):.2f}"
        lines.append(line)
    return "\n".join(lines)


def parse_description(text: str, family: str, agents: tuple[str, ...]) -> SceneState:
    """Cubes, grippers and tools back from the text; a cube touches what the text says it is in, the tools
    are where the grippers hold them at the home orientation."""
    identity = np.array([1.0, 0, 0, 0])
    objects, held, ee = {}, {}, {}
    for line in text.splitlines():
        line = line.strip()
        m = CUBE_LINE.match(line)
        if m and m.group(1) in CUBES:
            touching = {"inside dustpan": "dustpan", "inside trash_bin": "trash_bin"}.get(m.group(5), "table")
            objects[m.group(1)] = ObjectState(np.array([float(m.group(k)) for k in (2, 3, 4)]), identity,
                                              frozenset({touching}))
            continue
        m = GRIPPER_LINE.match(line)
        if m:
            quat = np.array(ALICE_QUAT if m.group(1) == "Alice" else BOB_QUAT)
            ee[m.group(1)] = (np.array([float(m.group(k)) for k in (2, 3, 4)]), quat)
            held[m.group(1)] = m.group(5)
    missing = [c for c in CUBES if c not in objects] + [a for a in agents if a not in ee]
    if missing:
        raise ValueError(f"scene description of {family} lacks {', '.join(missing)}")
    for tool, agent, p_tcp in (("dustpan", "Alice", PAN_ORIGIN_TCP), ("broom", "Bob", np.zeros(3))):
        objects[tool] = ObjectState(world(ee[agent][0], tuple(ee[agent][1]), p_tcp), identity,
                                    frozenset({agent}))
    return SceneState(objects, held, ee)
