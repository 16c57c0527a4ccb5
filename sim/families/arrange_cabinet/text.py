"""Arrange Cabinet's words: the prompt texts, the [Scene description] of a state, and its parsing back into a
state (doors, items and grippers as the text gives them)."""

from __future__ import annotations

import math
import re

import numpy as np

from sim.families.arrange_cabinet.layout import (
    CABINET_XY,
    CABINET_Z,
    COASTER_OF,
    COASTER_TOP,
    COASTERS,
    DOORS,
    HALF_H,
    HINGE_Y,
    INSIDE,
    ITEM_OFFSET,
    ITEMS,
    OPEN_ANGLE,
    SIDE,
    in_place,
    is_open,
)
from sim.families.arrange_cabinet.rules import handle
from sim.families.common import ALL_WAIT_NOTE, POINT
from sim.families.family import PromptTexts
from sim.geometry import compose, quat_from_yaw
from sim.state import ObjectState, SceneState

TEXTS = PromptTexts(
    task_context=(
        "[Task Description]\nThree robots, Alice, Bob and Chad, stand around a table with a cabinet on its "
        "left side. The cabinet has two doors; the mug is on its upper shelf and the cup on its lower shelf. "
        "Both doors must be opened and held open while the mug goes onto mug_coaster and the cup onto "
        "cup_coaster. Alice can reach left_door_handle, mug and cup; Bob can reach right_door_handle; Chad "
        "can reach right_door_handle, mug and cup."),
    action_options=(
        "[Action Options]\n1) PICK <left_door_handle or right_door_handle>: grasp a door's handle, only "
        "when your gripper is empty.\n2) OPEN <left_door_handle or right_door_handle>: swing open the door "
        "whose handle you hold; you keep holding it.\n3) PICK <mug or cup> PLACE <mug_coaster or "
        "cup_coaster>: take the object out of the cabinet and put it on a coaster, in one action.\n"
        "4) WAIT: do nothing this round; a robot holding a door keeps it open by WAITing."),
    output_example=(
        "NAME Alice ACTION PICK left_door_handle\nNAME Bob ACTION OPEN right_door_handle\n"
        "NAME Chad ACTION PICK mug PLACE mug_coaster"),
    agent_goals={"Alice": "open the left door and hold it open", "Bob": "open the right door and hold it open",
                 "Chad": "put the mug on mug_coaster and the cup on cup_coaster once both doors are open"},
    agent_note=ALL_WAIT_NOTE,
)
DOOR_LINE = re.compile(rf"(left|right) door is (open|closed), (\w+) is at {POINT}")
ITEM_LINE = re.compile(rf"^(mug|cup) is (inside cabinet|on its coaster|at {POINT})$")
GRIPPER_LINE = re.compile(r"^(\w+)'s gripper is at \((-?[\d.]+) (-?[\d.]+) (-?[\d.]+)\), holding (\w+)$")


def describe(state: SceneState, agents: tuple[str, ...]) -> str:
    """Each door open or closed with its handle's place, each item inside, on its coaster or where it is, and
    every gripper with what it holds."""
    doors = []
    for door in DOORS:
        side = door.split("_")[0]
        h = handle(state, door)
        doors.append(f"{side} door is {'open' if is_open(state, door) else 'closed'}, {door} is at "
                     f"({h[0]:.1f}, {h[1]:.1f}, {h[2]:.1f})")
    lines = ["[Scene description]", ", ".join(doors)]
    cab = state.obstacles.get("cabinet")
    for item in ITEMS:
        o = state.objects[item]
        if in_place(state, item):
            where = "on its coaster"
        elif cab is not None and float(np.linalg.norm(o.position - cab.position)) < INSIDE:
            where = "inside cabinet"
        else:
            where = f"at ({o.position[0]:.1f}, {o.position[1]:.1f}, {o.position[2]:.1f})"
        lines.append(f"{item} is {where}")
    for a in agents:
        p = state.ee[a][0]
        lines.append(f"{a}'s gripper is at ({p[0]:.1f} {p[1]:.1f} {p[2]:.1f}), holding "
                     f"{state.held.get(a) or 'nothing'}")
    return "\n".join(lines)


def parse_description(text: str, family: str, movable: tuple[str, ...], agents: tuple[str, ...]) -> SceneState:
    """Doors open or closed (at their open angle or 0, hinged where a default cabinet has them), items inside
    a default cabinet, on their coasters or where the text says, grippers' positions and holds."""
    identity = np.array([1.0, 0, 0, 0])
    objects: dict[str, ObjectState] = {}
    held: dict[str, str | None] = {}
    ee: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    cab_pos = np.array([*CABINET_XY, sum(CABINET_Z) / 2])
    for door_m in DOOR_LINE.finditer(text):
        door = door_m.group(3)
        if door not in DOORS:
            continue
        angle = OPEN_ANGLE[door] if door_m.group(2) == "open" else 0.0
        hinge, q = compose(cab_pos, quat_from_yaw(math.pi / 2), np.array([0.34 * SIDE[door], HINGE_Y, 0.0]),
                           quat_from_yaw(angle))
        objects[door] = ObjectState(hinge, q, frozenset(), angle)
    for line in text.splitlines():
        line = line.strip()
        if (m := ITEM_LINE.match(line)) is not None:
            item = m.group(1)
            if m.group(2) == "inside cabinet":
                dx, dy = ITEM_OFFSET[item]
                p = cab_pos + np.array([dx, dy, 0.0])
            elif m.group(2) == "on its coaster":
                x, y = COASTERS[COASTER_OF[item]]
                p = np.array([x, y, COASTER_TOP + HALF_H[item]])
            else:
                p = np.array([float(m.group(k)) for k in (3, 4, 5)])
            objects[item] = ObjectState(p, identity, frozenset())
        elif (m := GRIPPER_LINE.match(line)) is not None and m.group(1) in agents:
            ee[m.group(1)] = (np.array([float(m.group(k)) for k in (2, 3, 4)]), identity)
            held[m.group(1)] = None if m.group(5) == "nothing" else m.group(5)
    missing = [o for o in movable if o not in objects] + [a for a in agents if a not in held]
    if missing:
        raise ValueError(f"scene description of {family} lacks {', '.join(missing)}")
    return SceneState(objects, held, ee, {"cabinet": ObjectState(cab_pos, quat_from_yaw(math.pi / 2),
                                                                 frozenset())})
