"""Arrange Cabinet's expert: Alice and Bob pick the handles and open the doors, then hold them (WAIT) while
Chad takes the mug, then the cup; and S_base, the rounds that takes."""

from __future__ import annotations

from sim.families.arrange_cabinet.layout import COASTER_OF, DOOR_AGENTS, ITEMS, in_place, is_open, region_of
from sim.families.arrange_cabinet.rules import success
from sim.plan import WAIT, Action, Step
from sim.state import SceneState
from sim.task import TaskSpec


def s_base(task: TaskSpec) -> int:
    """Pick both handles, open both doors, then one item per round (Chad alone may take them)."""
    return 2 + sum(1 for item in ITEMS if region_of(task.objects[item].position) == "cabinet")


def expert_step(state: SceneState, agents: tuple[str, ...]) -> Step | None:
    """The next round: each closed door's agent picks or opens it; once both are open, Chad takes an item."""
    if success(state):
        return None
    acts = {a: Action(WAIT) for a in agents}
    for door, agent in DOOR_AGENTS.items():
        if is_open(state, door):
            continue
        acts[agent] = Action("OPEN", door) if state.held.get(agent) == door else Action("PICK", door)
    if any(a.verb != WAIT for a in acts.values()):
        return Step(acts)
    for item in ITEMS:
        if not in_place(state, item):
            acts["Chad"] = Action("PICK", item, COASTER_OF[item])
            return Step(acts)
    return None

