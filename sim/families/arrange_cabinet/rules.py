"""Arrange Cabinet's rules: grasp points, how an action expands into phases (a door's OPEN along its arc), the
task checks with RoCoBench's messages, success and what is unmet."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

from sim.families.arrange_cabinet.layout import (
    APPROACH_YAW,
    COASTER_TOP,
    COASTERS,
    DOORS,
    DROP,
    GRASP_DEPTH,
    GRIP,
    HALF_H,
    ITEMS,
    LIFT,
    NO_DOORS,
    OPEN_ANGLE,
    OPEN_PHASES,
    PRE_GRASP,
    Q_FLIP,
    Q_SIDE,
    RADIUS,
    SUCCESS_RADIUS,
    approach,
    goal,
    in_place,
    rot,
    unalias,
)
from sim.families.bodies import Quat
from sim.families.common import hand_rules
from sim.families.family import Phase, Target
from sim.geometry import quat_from_yaw, quat_mul, quat_to_mat
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState


def _point(v: Iterable[float]) -> Point:
    x, y, z = (float(c) for c in v)
    return (x, y, z)


def _quat(v: Iterable[float]) -> Quat:
    w, x, y, z = (float(c) for c in v)
    return (w, x, y, z)


def handle(state: SceneState, door: str) -> np.ndarray:
    """A door handle's grasp site in the world, wherever the door has turned."""
    o = state.objects[door]
    return o.position + quat_to_mat(o.quat) @ np.array(GRIP[door])


def side_quats(agent: str, item: str) -> tuple[Quat, ...]:
    """The side grasp in the world (the tool's z along the approach), fingers opening horizontally either way."""
    q = quat_mul(quat_from_yaw(math.pi / 2 + APPROACH_YAW.get((agent, item), 0.0)), Q_SIDE)
    return (tuple(q), tuple(quat_mul(q, Q_FLIP)))


def grasp_point(state: SceneState, robot: str, agent: str, obj: str) -> Point:
    """A handle's grasp site; an item's +x side at its middle height, less the depth the tool reaches in."""
    if obj in DOORS:
        return _point(handle(state, obj))
    p = state.objects[obj].position + (RADIUS - GRASP_DEPTH[robot]) * approach(agent, obj)
    return (float(p[0]), float(p[1]), float(p[2]))


def expand(state: SceneState, robot: str, agent: str, action: Action) -> list[Phase]:
    """A handle's PICK from PRE_GRASP out, a door's OPEN along its arc, an item's PICK ... PLACE in five phases."""
    obj = unalias(action.obj)
    if action.verb == "PICK" and obj in DOORS and not action.target:
        q_door = state.objects[obj].quat
        quats = tuple(tuple(quat_mul(q_door, q)) for q in (Q_SIDE, quat_mul(Q_SIDE, Q_FLIP)))
        grip = handle(state, obj)
        out = quat_to_mat(q_door) @ np.array([0.0, -1.0, 0.0])
        pre = Target(_point(grip + PRE_GRASP * out), quats)
        return [Phase(pre), Phase(Target(_point(grip), quats), grasp=obj)]
    if action.verb == "OPEN" and obj in DOORS:
        return _open_phases(state, agent, obj)
    if action.verb == "PICK" and obj in ITEMS and action.target in COASTERS:
        quats = side_quats(agent, obj)
        grip = np.array(grasp_point(state, robot, agent, obj))
        pre = grip + PRE_GRASP * approach(agent, obj)
        lifted = pre + np.array([0.0, 0.0, LIFT])
        x, y = COASTERS[action.target]
        z_centre = state.objects[obj].position[2]
        place = (x + (grip[0] - state.objects[obj].position[0]), y + (grip[1] - state.objects[obj].position[1]),
                 COASTER_TOP + HALF_H[obj] + DROP + (grip[2] - z_centre))
        return [Phase(Target(_point(pre), quats)),
                Phase(Target(_point(grip), quats), grasp=obj),
                Phase(Target(_point(lifted))),
                Phase(Target(_point(place)), release=obj), Phase(home=True)]
    return []


def _open_phases(state: SceneState, agent: str, door: str) -> list[Phase]:
    """The gripper's present pose turned about the door's hinge axis in equal parts up to OPEN_ANGLE: the
    weld keeps the pose it closed at, so the tool follows the door's arc exactly."""
    o = state.objects[door]
    axis_point = o.position
    turn = OPEN_ANGLE[door] - (o.angle or 0.0)
    p_ee, q_ee = state.ee[agent]
    out = []
    for k in range(1, OPEN_PHASES + 1):
        a = turn * k / OPEN_PHASES
        p = axis_point + rot(a, tuple(p_ee - axis_point))
        q = quat_mul(quat_from_yaw(a), q_ee)
        out.append(Phase(Target(_point(p), (_quat(q),))))
    return out


def rule_violations(state: SceneState, step: Step, movable: tuple[str, ...]) -> list[str]:
    """RoCoBench's task checks and messages, then the shared hand rules on what is left."""
    out = []
    acting = False
    rest: dict[str, Action] = {}
    for agent, act in step.actions.items():
        if act.verb == WAIT:
            continue
        acting = True
        obj = unalias(act.obj)
        if act.verb == "OPEN":
            if obj not in DOORS:
                out.append(f"{agent}'s ACTION is invalid: Only left_door and right_door can be opened.")
            elif agent in NO_DOORS:
                out.append(f"{agent} cannot reach door")
            elif state.held.get(agent) != obj:
                out.append(f"{agent} is not holding {obj}, it must first PICK it.")
            continue
        if obj in DOORS:
            if agent in NO_DOORS:
                out.append(f"{agent} cannot reach door")
            elif act.verb != "PICK" or act.target:
                out.append(f"{agent}'s ACTION is invalid: a door handle can only be PICKed or OPENed")
        elif act.verb in ("PICK", "PLACE") and obj in ITEMS and (act.verb != "PICK" or not act.target):
            out.append(f"{agent}'s ACTION must contain both PICK and PLACE")
            continue
        elif act.verb == "PICK" and act.target and act.target not in COASTERS:
            out.append(f"{agent}'s ACTION is invalid, {act.target} is not a coaster (mug_coaster, cup_coaster)")
        rest[agent] = Action(act.verb, obj, act.target)
    out += hand_rules(state, Step(rest), movable)
    if not acting:
        out.append("At least one robot should be acting, you can't all WAIT.")
    return out


def success(state: SceneState) -> bool:
    """Both items let go near their goals."""
    return all(in_place(state, item) for item in ITEMS)


def unmet(state: SceneState) -> list[str]:
    """How far each item not in place is from its coaster, and who holds it."""
    return [f"{item} is {float(np.linalg.norm(state.objects[item].position - goal(item))):.2f} m from its "
            f"coaster" + (f", held by {state.holder(item)}" if state.holder(item) is not None else "")
            + f" (in place: let go within {SUCCESS_RADIUS} m)" for item in ITEMS if not in_place(state, item)]
