"""Sweep Floor's rules: the phases of MOVE, SWEEP and DUMP, the task checks (facts 6.5) and success (facts 6.6)."""

from __future__ import annotations

import math

import numpy as np

from sim.families.family import Phase, Target
from sim.families.sweep_floor.layout import (
    ALICE_MOVE_Z,
    ALICE_QUAT,
    BEHIND,
    BIN_BOTTOM,
    BOB_QUAT,
    CUBES,
    DUMP_RIM,
    DUMP_TILT,
    HOVER_Z,
    LIFT_Z,
    PAN_RIM_TCP,
    SUCCESS_RADIUS,
    SWEEP_Z,
    line,
    move_target,
    pt,
    rot,
    state_rim,
    tilted,
    where,
)
from sim.plan import WAIT, Action, Step
from sim.state import SceneState


def expand(state: SceneState, agent: str, action: Action) -> list[Phase]:
    """MOVE: over to the cube's MOVE pose; SWEEP: down behind the cube, push to the rim, back; DUMP: to the bin's
    right, tip about the rim, home."""
    cur = np.array(state.ee[agent][0])
    if action.verb == "MOVE" and action.obj in CUBES:
        goal = move_target(state, agent, action.obj)
        quat = ALICE_QUAT if agent == "Alice" else BOB_QUAT
        travel = max(cur[2], goal[2]) + (0.02 if agent == "Alice" else 0.0)
        if agent == "Alice" and cur[2] > ALICE_MOVE_Z + 0.05:
            travel = max(cur[2] - 0.1, ALICE_MOVE_Z + 0.09)
        wps = (pt((cur[0], cur[1], travel)), pt((goal[0], goal[1], travel)))
        return [Phase(Target(goal, (quat,)), wps)]
    if action.verb == "SWEEP" and action.obj in CUBES and agent == "Bob":
        x, y, _ = state.objects[action.obj].position
        rim = state_rim(state)
        down = pt((x, y + BEHIND, SWEEP_Z))
        end = pt((rim[0], rim[1], SWEEP_Z))
        back = pt((x, y + BEHIND, HOVER_Z))
        q = (BOB_QUAT,)
        return [Phase(Target(down, q)), Phase(Target(end, q), line(down, end)),
                Phase(Target(back, q), (*line(end, down), down))]
    if action.verb == "DUMP" and agent == "Alice":
        rim = np.array(DUMP_RIM)
        level = pt(rim - rot(tilted(0.0), tuple(PAN_RIM_TCP)))
        lift = (pt((cur[0], cur[1], LIFT_Z)), pt((level[0], level[1], LIFT_Z)))
        steps = max(2, int(math.ceil(DUMP_TILT / math.radians(15))))
        tilts = [DUMP_TILT * k / steps for k in range(1, steps)]
        tipping = tuple(pt(rim - rot(tilted(t), tuple(PAN_RIM_TCP))) for t in tilts)
        tipped = pt(rim - rot(tilted(DUMP_TILT), tuple(PAN_RIM_TCP)))
        return [Phase(Target(level, (tilted(0.0),)), lift),
                Phase(Target(tipped, (tilted(DUMP_TILT),)), tipping), Phase(home=True)]
    return []


def rule_violations(state: SceneState, step: Step) -> list[str]:
    """Facts 6.5's task checks, and who may SWEEP and DUMP (the tool's holder)."""
    out = []
    acts = step.actions
    for agent, act in acts.items():
        if act.verb == "MOVE" and (not act.obj or "cube" not in act.obj):
            out.append("MOVE target must be a cube, you can directly dump without moving to trash_bin")
        elif act.verb in ("MOVE", "SWEEP") and act.obj not in CUBES:
            out.append(f"{agent}'s ACTION is invalid, {act.obj} does not exist in the environment")
        elif act.verb == "SWEEP" and state.held.get(agent) != "broom":
            out.append(f"{agent} can't SWEEP, only the robot holding the broom can SWEEP")
        elif act.verb == "SWEEP" and act.obj in CUBES and where(state, act.obj) != "table":
            out.append(f"{agent} can't SWEEP {act.obj}, it is not on the table")
        elif act.verb == "DUMP" and state.held.get(agent) != "dustpan":
            out.append(f"{agent} can't DUMP, only the robot holding the dustpan can DUMP")
    sweepers = [a for a, act in acts.items() if act.verb == "SWEEP" and state.held.get(a) == "broom"]
    for sweeper in sweepers:
        for other, act in acts.items():
            if other != sweeper and act.verb != WAIT:
                out.append(f"{other} must WAIT while {sweeper} SWEEPs")
    if any(act.verb == "DUMP" for act in acts.values()):
        out += [f"Bad action for {a}, it can only MOVE or WAIT" for a, act in acts.items()
                if act.verb not in ("DUMP", "MOVE", WAIT)]
    return out


def success(state: SceneState) -> bool:
    """Facts 6.6: every cube within 0.2 m (3-D) of the bin floor's centre."""
    return all(math.dist(state.objects[c].position, BIN_BOTTOM) <= SUCCESS_RADIUS for c in CUBES)


def unmet(state: SceneState) -> list[str]:
    """Each cube further than the success radius from the bin floor's centre, with its distance."""
    return [f"{c} is {d:.2f} m from the bin floor's centre (at most {SUCCESS_RADIUS} m)" for c in CUBES
            if (d := math.dist(state.objects[c].position, BIN_BOTTOM)) > SUCCESS_RADIUS]
