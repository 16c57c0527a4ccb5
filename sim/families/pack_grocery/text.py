"""Pack Grocery's prompt texts and scene description: each item's top point and whether it lies on the table or
in a slot, the slots, the grippers; and the parse back that the offline LLM stand-in plans from."""

from __future__ import annotations

import re

import numpy as np

from sim.families.common import POINT, gripper_lines, read_gripper
from sim.families.family import PromptTexts
from sim.families.pack_grocery.layout import ITEMS, SLOTS, item_top, packed, slot_of
from sim.state import ObjectState, SceneState

TEXTS = PromptTexts(
    task_context=(
        "[Task Description]\nTwo robots, Alice and Bob, each hold a gripper. They must put all the groceries "
        "on the table (apple, banana, milk, soda_can, bread, cereal) into the bin, one item per slot. "
        "Alice stands at the front of the table and Bob at the back; both can reach the whole table."),
    action_options=(
        "[Action Options]\n1) PICK <obj> PATH <path>: pick up an item, only when your gripper is empty.\n"
        "2) PLACE <obj> <slot> PATH <path>: put the item you hold into a bin slot (bin_front_left, "
        "bin_front_middle, bin_front_right, bin_back_left, bin_back_middle, bin_back_right).\n"
        "3) WAIT PATH <path>: stay where you are."),
    output_example=(
        "NAME Alice ACTION PICK apple PATH [(0.10, 0.20, 0.50), (0.00, 0.30, 0.50), (-0.10, 0.35, 0.45), "
        "(-0.20, 0.40, 0.35)]\nNAME Bob ACTION PLACE banana bin_back_left PATH [...]"),
    path_instruction=(
        "[How to plan PATH]\nPlan 4 gripper positions from your current gripper position to the target: "
        "smooth and evenly spaced, above every item on the way, clear of the other robot and the bin walls, "
        "below 0.8 and above the table height 0.25. Lift vertically after a PICK before moving to a slot. "
        "If IK failed, choose more reachable points; if a collision is reported, move the path away from "
        "the named bodies; if the path is uneven, make the distances between points equal."),
    path_notes=(
        "Keep every point of a PICK path above the items on the table and come down on the item from about 0.2 "
        "above it; after a PICK, lift vertically before moving to a slot. A WAIT also needs a PATH: repeat your "
        "current gripper position as every point."),
)


def describe(state: SceneState, agents: tuple[str, ...]) -> str:
    """The [Scene description]: every item 5 cm above its top, where it lies, the slots and the grippers."""
    lines = ["[Scene description]",
             "The robots must stay below height 0.8 and above the table height 0.25."]
    for item in ITEMS:
        top = item_top(state, item) + np.array([0, 0, 0.05])
        where = f"inside slot {slot_of(state, item)}" if packed(state, item) else "on table"
        lines.append(f"{item}: ({top[0]:.2f}, {top[1]:.2f}, {top[2]:.2f}), {where}")
    for slot, (x, y, z) in SLOTS.items():
        lines.append(f"{slot}: ({x:.2f}, {y:.2f}, {z:.2f})")
    lines += gripper_lines(state, agents)
    return "\n".join(lines)


def parse_description(text: str, agents: tuple[str, ...], family: str) -> SceneState:
    """Items back from their top coordinates (packed ones touch the bin), grippers' positions and holds;
    orientations are not in the text and come back as identity."""
    item_re = re.compile(rf"^(\w+): {POINT}, (on table|inside slot \w+)$")
    identity = np.array([1.0, 0, 0, 0])
    objects: dict[str, ObjectState] = {}
    held: dict[str, str | None] = {}
    ee: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for line in text.splitlines():
        m = item_re.match(line.strip())
        if m and m.group(1) in ITEMS:
            name = m.group(1)
            top = np.array([float(m.group(k)) for k in (2, 3, 4)]) - np.array([0, 0, 0.05])
            touching = frozenset({"bin"} if m.group(5).startswith("inside") else {"table"})
            objects[name] = ObjectState(top - np.array([0, 0, ITEMS[name][0][2]]), identity, touching)
        read_gripper(line, agents, ee, held)
    missing = [i for i in ITEMS if i not in objects] + [a for a in agents if a not in ee]
    if missing:
        raise ValueError(f"scene description of {family} lacks {', '.join(missing)}")
    return SceneState(objects, held, ee)
