"""Sort Cubes' prompt texts and scene description: the [Scene description] lines (each cube's panel, each robot's
hold and reach) and their parsing back into a state for the offline stand-in."""

from __future__ import annotations

import math

import numpy as np

from sim.families.common import ALL_WAIT_NOTE
from sim.families.family import PromptTexts
from sim.families.sort_cubes.layout import (
    CUBE_HEIGHT,
    LINE_Y,
    PANEL_X,
    PLATE_HALF,
    REACH,
    TARGET_PANELS,
    panel_of,
    support_top,
)
from sim.scene import TABLE_TOP_Z
from sim.state import ObjectState, SceneState

TEXTS = PromptTexts(
    task_context=(
        "[Task Description]\nThree robots, Alice, Bob and Chad, stand along a line of 7 panels on a table, "
        "panel1 to panel7 from left to right. Cubes must be sorted onto their own coloured panels: "
        "Alice must put blue_square on panel2, Bob must put pink_polygon on panel4, Chad must put "
        "yellow_trapezoid on panel6. Alice can reach panel1, panel2, panel3; Bob can reach panel3, panel4, "
        "panel5; Chad can reach panel5, panel6, panel7. Hand cubes over on the shared panels."),
    action_options=(
        "[Action Options]\n1) PICK <cube> PLACE <panel>: pick a cube from a panel you can reach and place it "
        "on a panel you can reach. A cube can only be placed on its own target panel, panel1, panel3, panel5 "
        "or panel7.\n2) WAIT: do nothing this round."),
    output_example=(
        "NAME Alice ACTION PICK red_square PLACE panel3\nNAME Bob ACTION WAIT\n"
        "NAME Chad ACTION PICK green_trapezoid PLACE panel6"),
    agent_goals={"Alice": "put blue_square on panel2", "Bob": "put pink_polygon on panel4",
                 "Chad": "put yellow_trapezoid on panel6"},
    agent_note=ALL_WAIT_NOTE,
)


def describe(state: SceneState, agents: tuple[str, ...], cubes: tuple[str, ...]) -> str:
    """Each cube "in" its plate or "on" a panel, then each robot's hold and the cubes it can and can't reach."""
    lines = ["[Scene description]"]
    for cube in cubes:
        panel = panel_of(state, cube)
        o = state.objects[cube]
        inside = panel in TARGET_PANELS and (
            panel in o.touching or math.hypot(o.position[0] - PANEL_X[panel], o.position[1] - LINE_Y) < 0.1)
        lines.append(f"{cube} is {'in' if inside else 'on'} {panel}")
    for name in agents:
        held = state.held.get(name)
        reach = [c for c in cubes if panel_of(state, c) in REACH[name]]
        rest = [c for c in cubes if c not in reach]
        lines.append(f"{name}'s gripper is {'holding ' + held if held else 'empty'}, can reach cubes: "
                     f"{', '.join(reach) or 'none'}, can't reach cubes: {', '.join(rest) or 'none'}")
    return "\n".join(lines)


def parse_description(text: str, family: str, cubes: tuple[str, ...]) -> SceneState:
    """Cubes at their panels' centres (a cube "on" a target panel sits off its plate), grippers' holds;
    end effectors are not in the text and come back at the origin."""
    objects, held = {}, {}
    for line in text.splitlines():
        words = line.strip().split()
        if len(words) == 4 and words[0] in cubes and words[2] in ("in", "on") and words[3] in PANEL_X:
            cube, panel = words[0], words[3]
            plate = panel in TARGET_PANELS
            inside = plate and words[2] == "in"
            z = (support_top(panel) if inside else TABLE_TOP_Z) + CUBE_HEIGHT[cube] / 2
            y = LINE_Y + (0.0 if inside or not plate else PLATE_HALF[1] + 0.05)
            objects[cube] = ObjectState(np.array([PANEL_X[panel], y, z]), np.array([1.0, 0, 0, 0]),
                                        frozenset({panel} if inside else {"table"}))
        elif words and words[0].endswith("'s") and words[0][:-2] in REACH and "gripper is" in line:
            grip = line.split("gripper is", 1)[1].split(",", 1)[0].split()
            held[words[0][:-2]] = grip[1] if len(grip) > 1 and grip[0] == "holding" else None
    missing = [c for c in cubes if c not in objects] + [a for a in REACH if a not in held]
    if missing:
        raise ValueError(f"scene description of {family} lacks {', '.join(missing)}")
    ee = {a: (np.zeros(3), np.array([1.0, 0, 0, 0])) for a in REACH}
    return SceneState(objects, held, ee)
