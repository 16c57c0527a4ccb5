"""Sort Cubes' action rules: where a robot grasps a cube, the phases of a PICK ... PLACE, and the rule messages
of a step."""

from __future__ import annotations

from sim.families.common import hand_rules, top_grasp_quats
from sim.families.family import Phase, Target
from sim.families.sort_cubes.layout import (
    CUBE_HEIGHT,
    DROP_CLEARANCE,
    GOAL,
    GRASP_DEPTH,
    LINE_Y,
    PANEL_X,
    SHARED_OFFSET,
    SYMMETRY,
    TARGET_PANELS,
    support_top,
)
from sim.geometry import yaw_from_quat
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState


def grasp_point(state: SceneState, robot: str, obj: str) -> Point:
    """The top centre of the cube as it stands (a tipped cube is still taken from above), less the depth
    the robot's tool reaches into it."""
    o = state.objects[obj]
    depth = GRASP_DEPTH[robot]
    return (float(o.position[0]), float(o.position[1]), float(o.position[2] + CUBE_HEIGHT[obj] / 2 - depth))


def expand(state: SceneState, agent: str, robot: str, action: Action) -> list[Phase]:
    """A PICK ... PLACE as grasp from above, place (off-centre on a shared panel, per robot), go home."""
    if action.verb != "PICK" or not action.target:
        return []
    depth = GRASP_DEPTH[robot]
    cube, panel = action.obj, action.target
    if cube is None:
        raise KeyError("a PICK ... PLACE names the cube it moves")
    o = state.objects[cube]
    h = CUBE_HEIGHT[cube]
    yaw = yaw_from_quat(o.quat)
    pick = Target(grasp_point(state, robot, cube), top_grasp_quats(yaw, SYMMETRY[cube], state.ee[agent][1]))
    dx, dy = SHARED_OFFSET.get((panel, agent), SHARED_OFFSET.get((panel, None), (0.0, 0.0)))
    place = Target((PANEL_X[panel] + dx, LINE_Y + dy, support_top(panel) + h - depth + DROP_CLEARANCE))
    return [Phase(pick, grasp=cube), Phase(place, release=cube), Phase(home=True)]


def rule_violations(state: SceneState, step: Step, cubes: tuple[str, ...]) -> list[str]:
    """RoCoBench's messages: a move must be PICK and PLACE onto a panel, a cube onto no other cube's plate,
    the shared hand rules, and not every robot WAITing."""
    out = []
    acting = False
    for agent, act in step.actions.items():
        if act.verb == WAIT:
            continue
        acting = True
        if act.verb != "PICK" or not act.target or not act.obj:
            out.append(f"{agent}'s ACTION must contain both PICK and PLACE")
            continue
        if act.target not in PANEL_X:
            out.append(f"{agent}'s ACTION is not valid, {act.target} is not a panel")
        elif act.obj in GOAL and act.target in TARGET_PANELS and act.target != GOAL[act.obj]:
            out.append(f"{agent}'s ACTION is not valid, {act.obj} cube can only be placed on "
                       f"{GOAL[act.obj]}, panel3, panel5, but not on {act.target}")
    out += hand_rules(state, step, cubes)
    if not acting:
        out.append("You can't all WAIT. The task is not complete, at least one robot should be acting.")
    return out
