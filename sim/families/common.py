"""Helpers that several families share: geometry of objects, top grasps, generic PICK/PLACE rules."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

import mujoco
import numpy as np

from sim.families.bodies import Quat
from sim.geometry import angle_between, quat_from_yaw
from sim.plan import Point, Step
from sim.state import SceneState


def add_free_object(spec: mujoco.MjSpec, name: str, pos: list[float], geoms: list[dict],
                    visuals: Sequence[dict] = ()) -> mujoco.MjsBody:
    """A movable object: one body with a free joint named like it, colliders and visual-only geoms."""
    body = spec.worldbody.add_body(name=name, pos=pos)
    body.add_freejoint(name=name)
    for g in geoms:
        body.add_geom(**g)
    for g in visuals:
        body.add_geom(contype=0, conaffinity=0, density=0, group=1, **g)
    return body


def top_grasp_quats(yaw: float, symmetry: int, preferred_quat: np.ndarray) -> tuple[Quat, ...]:
    """End-effector orientations that grasp an object of yaw `yaw` from above, one per symmetric yaw,
    closest to the end effector's current orientation first (least wrist turn)."""
    quats = [quat_from_yaw(yaw + 2 * math.pi * k / symmetry) for k in range(symmetry)]
    quats.sort(key=lambda q: angle_between(q, preferred_quat))
    return tuple(tuple(q) for q in quats)


def hand_rules(state: SceneState, step: Step, known: tuple[str, ...], two_handed: tuple[str, ...] = ()) -> list[str]:
    """Rules every pick-and-place family has: known objects, empty hand to PICK, held object to PLACE,
    no object picked twice or taken from another robot's hand, except the `two_handed` ones, which two
    robots may hold at once."""
    out = []
    picked: dict[str, str] = {}
    for agent, act in step.actions.items():
        if act.obj is None:
            continue
        if act.obj not in known:
            out.append(f"{agent}'s ACTION is invalid, {act.obj} does not exist in the environment")
            continue
        holders = state.holders(act.obj)
        shared = act.obj in two_handed
        if act.verb == "PICK":
            others = [h for h in holders if h != agent]
            if state.held.get(agent):
                out.append(f"{agent} is already holding an object {state.held[agent]}, it can't PICK {act.obj}")
            elif others and not shared:
                out.append(f"{agent} can't PICK {act.obj}, it is held by {others[0]}")
            elif len(others) > 1:
                out.append(f"{agent} can't PICK {act.obj}, it is held by {others[0]} and {others[1]}")
            elif act.obj in picked and not shared:
                out.append(f"{agent} and {picked[act.obj]} can't both PICK {act.obj}")
            picked[act.obj] = agent
        elif act.verb == "PLACE" and agent not in holders:
            out.append(f"{agent} can't PLACE {act.obj}, robot {agent} is not in contact with it")
    return out


def even_path(p0: Point, p1: Point, z_travel: float, n: int = 4) -> tuple[Point, ...]:
    """n points evenly spaced along up - across - down from p0 to p1 (both ends excluded): a PATH that passes
    a family's evenness rule."""
    corners = [np.array(p0, float), np.array([p0[0], p0[1], z_travel]), np.array([p1[0], p1[1], z_travel]),
               np.array(p1, float)]
    seg = [float(np.linalg.norm(b - a)) for a, b in zip(corners[:-1], corners[1:], strict=True)]
    out: list[Point] = []
    for k in range(1, n + 1):
        s = sum(seg) * k / (n + 1)
        for i, length in enumerate(seg):
            if s <= length or i == len(seg) - 1:
                p = corners[i] + (corners[i + 1] - corners[i]) * (min(s / length, 1.0) if length > 0 else 0.0)
                x, y, z = (round(float(v), 3) for v in p)
                out.append((x, y, z))
                break
            s -= length
    return tuple(out)


# The agent note of RoCoBench's prompts in the families whose rules refuse a round where every robot WAITs
# (facts 11.2: Sort Cubes and Arrange Cabinet).
ALL_WAIT_NOTE = "At least one robot must act in every round; you can't all WAIT."
POINT = r"\(\s*(-?\d+(?:\.\d+)?)\s*,\s*(-?\d+(?:\.\d+)?)\s*,\s*(-?\d+(?:\.\d+)?)\s*\)"  # "(x, y, z)"
_GRIPPER = re.compile(rf"^(\w+)'s gripper: {POINT}, holding (\w+)$")


def gripper_lines(state: SceneState, agents: tuple[str, ...]) -> list[str]:
    """The scene text's line per robot: where its gripper is and what it holds (Pack Grocery's format)."""
    out = []
    for a in agents:
        p = state.ee[a][0]
        out.append(f"{a}'s gripper: ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}), holding {state.held.get(a) or 'nothing'}")
    return out


def read_gripper(line: str, agents: tuple[str, ...], ee: dict[str, tuple[np.ndarray, np.ndarray]],
                 held: dict[str, str | None]) -> bool:
    """Read one of `gripper_lines` back into `ee` (position, identity orientation) and `held`; False if the
    line is not one."""
    m = _GRIPPER.match(line.strip())
    if not m or m.group(1) not in agents:
        return False
    ee[m.group(1)] = (np.array([float(m.group(k)) for k in (2, 3, 4)]), np.array([1.0, 0, 0, 0]))
    held[m.group(1)] = None if m.group(5) == "nothing" else m.group(5)
    return True
