"""Move Rope's expert: both robots PICK their ends together, then PUT them together, carried over the wall."""

from __future__ import annotations

from sim.families.common import even_path
from sim.families.move_rope.layout import (
    CARRY_OVER_WALL,
    CARRY_Z,
    ENDS,
    GROOVE_ENDS,
    PATH_POINTS,
    WALL_HALF,
    grasp_point,
    put_point,
)
from sim.plan import Action, Step
from sim.state import SceneState
from sim.task import TaskSpec


def assignment(state: SceneState) -> dict[str, str]:
    """Each robot's end: Alice (at the front) the one nearer the front edge, Bob the other (the Panda's reach
    from the back ends near y 0.25 at the table top)."""
    front, back = (state.objects[e].position for e in ENDS)
    alice_front = front[1] <= back[1]
    return {"Alice": ENDS[0] if alice_front else ENDS[1], "Bob": ENDS[1] if alice_front else ENDS[0]}


def carry_z(state: SceneState) -> float:
    """The hands' travel height: CARRY_OVER_WALL above the wall's top face, or CARRY_Z with no wall."""
    wall = state.obstacles.get("obstacle_wall")
    if wall is None:
        return CARRY_Z
    return round(float(wall.position[2]) + WALL_HALF[2] + CARRY_OVER_WALL, 3)


def expert_step(state: SceneState, agents: tuple[str, ...]) -> Step | None:
    """Both PICK their ends (hovering over the rope at the carry height), then both PUT: the end further
    along -x to the left groove end, each hand travelling CARRY_OVER_WALL above the wall's top. A state
    where only one robot holds an end has no expert step."""
    carry = carry_z(state)
    held = {a: state.held.get(a) for a in agents}
    if all(h is None for h in held.values()):
        ends = assignment(state)
        return Step({a: Action("PICK", ends[a], path=even_path(
            tuple(state.ee[a][0]), grasp_point(state.objects[ends[a]].position), carry, PATH_POINTS))
            for a in ("Alice", "Bob")})
    ends_held = {a: h for a, h in held.items() if h in ENDS}
    if len(ends_held) < len(held) or len(set(ends_held.values())) < 2:
        return None
    order = sorted(ends_held, key=lambda a: state.objects[ends_held[a]].position[0])
    goals = dict(zip(order, GROOVE_ENDS, strict=True))
    return Step({a: Action("PUT", ends_held[a], goals[a], even_path(tuple(state.ee[a][0]), put_point(goals[a]),
                                                               carry, PATH_POINTS))
                 for a in ("Alice", "Bob")})


def s_base(task: TaskSpec) -> int:
    """One PICK of both ends, one PUT of both."""
    return 2
