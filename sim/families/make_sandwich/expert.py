"""Make Sandwich's expert: the recipe stacked one item a round, each picked ahead by the robot on its side; and
S_base, the expert's rounds for a scene, counted without physics."""

from __future__ import annotations

from sim.families.family import AgentSpec
from sim.families.make_sandwich.layout import BOARD, SIDE, TABLE, recipe_of, side_of, stacked_count
from sim.plan import WAIT, Action, Step
from sim.state import SceneState
from sim.task import TaskSpec


def expert_step(state: SceneState, agents: tuple[AgentSpec, ...]) -> Step | None:
    """The next item goes on the stack by whoever holds it; every other robot with an empty hand picks the
    earliest item still to stack that lies on its side (so it is ready when its turn comes)."""
    recipe = recipe_of(state.constraints)
    done = stacked_count(state)
    if done == len(recipe):
        return None
    actions = {}
    putting = False
    nxt = recipe[done]
    holder = state.holder(nxt)
    if holder is not None:
        actions[holder] = Action("PUT", nxt, BOARD if done == 0 else recipe[done - 1])
        putting = True
    for a in agents:
        if a.name in actions:
            continue
        held = state.held.get(a.name)
        if held is None:
            todo = [f for f in recipe[done:] if side_of(state, f) == SIDE[a.name]]
            actions[a.name] = Action("PICK", todo[0]) if todo else Action(WAIT)
        elif held not in recipe[done:] and not putting:
            actions[a.name] = Action("PUT", held, TABLE)
            putting = True
        else:
            actions[a.name] = Action(WAIT)
    if all(act.verb == WAIT for act in actions.values()):
        return None
    return Step({a.name: actions[a.name] for a in agents})


def s_base(task: TaskSpec, agents: tuple[AgentSpec, ...]) -> int:
    """The expert's rounds for the scene: items stacked one per round, each picked in an earlier round by the
    robot on its side, which holds one item at a time."""
    recipe = recipe_of(task.constraints)
    side = {f: "left" if task.objects[f].position[0] < 0 else "right" for f in recipe}
    held: dict[str, str | None] = {a.name: None for a in agents}
    done, rounds = 0, 0
    while done < len(recipe) and rounds < 4 * len(recipe):
        rounds += 1
        nxt = recipe[done]
        putter = next((a for a, h in held.items() if h == nxt), None)
        for a in held:
            if a == putter:
                held[a] = None
            elif held[a] is None:
                taken = set(held.values())
                todo = [f for f in recipe[done + (putter is not None):]
                        if side[f] == SIDE[a] and f not in taken]
                held[a] = todo[0] if todo else None
        done += putter is not None
    return rounds
