"""Pack Grocery's expert policy: each robot packs the items of its own row into its own slots, both at once."""

from __future__ import annotations

import numpy as np

from sim.families.common import even_path
from sim.families.family import Family
from sim.families.pack_grocery.layout import (
    ALICE_SLOTS,
    BIN_WALL_TOP,
    BOB_SLOTS,
    GRASP_DEPTH,
    ITEMS,
    PLACE_LIFT,
    SLOTS,
    TRAVEL_Z,
    item_top,
    packed,
    slot_of,
)
from sim.plan import Action, Step
from sim.state import SceneState
from sim.task import TaskSpec


def travel_z(state: SceneState, held: str | None) -> float:
    """Carry height: above every other item (packed ones too) by what hangs below the gripper."""
    tops = [item_top(state, i)[2] for i in ITEMS if i != held]
    hang = (2 * ITEMS[held][0][2] - GRASP_DEPTH) if held else 0.03
    return float(np.clip(max(tops + [BIN_WALL_TOP]) + hang + 0.05, *TRAVEL_Z))


def s_base(task: TaskSpec) -> int:
    """Each robot clears its own row with a PICK and a PLACE per item, both at once."""
    front = sum(1 for o in task.objects.values() if o.position[1] < 0.5)
    return 2 * max(front, len(task.objects) - front)


def expert_step(family: Family, state: SceneState) -> Step | None:
    """Alice clears the front row (y < 0.5) into the front slots, Bob the back row into the back slots,
    both at once: their grippers then stay on their own side of the table. A robot with nothing left
    in its row waits."""
    if family.success(state):
        return None
    holding = {a: state.held.get(a) for a in ("Alice", "Bob")}
    actions: dict[str, Action] = {}
    if any(holding.values()):
        taken = {slot_of(state, i) for i in ITEMS if packed(state, i)}
        for a, item in holding.items():
            own, other = (ALICE_SLOTS, BOB_SLOTS) if a == "Alice" else (BOB_SLOTS, ALICE_SLOTS)
            free = [s for s in own + other if s not in taken]
            if not item or not free:
                continue
            taken.add(free[0])
            x, y, z = SLOTS[free[0]]
            goal = (x, y, z + PLACE_LIFT.get(item, 0.0))
            path = even_path(tuple(state.ee[a][0]), goal, travel_z(state, item))
            actions[a] = Action("PLACE", item, free[0], path)
    else:
        todo = sorted((i for i in ITEMS if not packed(state, i)), key=lambda i: -state.objects[i].position[0])
        for a, in_row in (("Alice", lambda y: y < 0.5), ("Bob", lambda y: y >= 0.5)):
            mine = [i for i in todo if in_row(state.objects[i].position[1])]
            if not mine:
                continue
            goal = family.grasp_point(state, a, mine[0])
            actions[a] = Action("PICK", mine[0], path=even_path(tuple(state.ee[a][0]), goal,
                                                                travel_z(state, None)))
    if not actions:
        return None
    for a in ("Alice", "Bob"):
        actions.setdefault(a, family.idle_action(state, a))
    return Step({a: actions[a] for a in ("Alice", "Bob")})
