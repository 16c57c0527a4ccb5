"""Sweep Floor's cell: the cubes' panels, the bin, the tools' geometry and where each tool goes for a cube."""

from __future__ import annotations

import math

import numpy as np

from sim.geometry import quat_mul
from sim.plan import Point
from sim.scene import TABLE_TOP_Z
from sim.state import SceneState

CUBES = ("red_cube", "green_cube", "blue_cube")
CUBE_HALF = 0.025
CUBE_RGBA = {"red_cube": (0.839, 0.373, 0.373, 1), "green_cube": (0.008, 0.62, 0.451, 1),
             "blue_cube": (0.003, 0.451, 0.698, 1)}
PANELS_X = (0.30, 0.55, 0.80, 1.05)  # sampling rectangles panel2..panel5 at y 0.5 (facts 6.3)
PANEL_Y, PANEL_HALF = 0.5, (0.08, 0.10)
BIN = (-0.5, 0.5)  # trash bin centre (facts 6.3)
BIN_BOTTOM = (-0.5, 0.5, 0.13)  # the success rule's reference point: the bin floor box's centre
BIN_FLOOR_HALF = (0.12, 0.18, 0.04)
SUCCESS_RADIUS = 0.2
# Dustpan, in its own frame: x toward the mouth, origin at the floor's top centre.
PAN_FLOOR_HALF = (0.115, 0.115, 0.003)
PAN_WALL_H = 0.025  # [m] the walls' half height
PAN_WEDGE = 0.045  # [m] length of the mouth's wedge, from the floor's top edge down to its underside
PAN_GRASP = (-0.16, 0.0, 0.05)  # the handle point held in Alice's tcp
PAN_RIM = (PAN_FLOOR_HALF[0], 0.0, 0.0)  # the tool's reference site: the floor's front edge
PAN_HOVER = 0.001  # [m] the floor's underside above the table at MOVE
WELD_SOLREF = (0.005, 1.0)  # the tools' welds: 0.3 mm sag of the dustpan at home (MuJoCo's default 0.02: 2.5 mm)
# Broom, in its own frame: origin at the grasp (Bob's tcp), z up, head across y.
BROOM_BOTTOM = 0.30  # below the grasp (facts: 0.43 below the handle, which puts the rim beyond the Panda's reach)
BROOM_HEAD_HALF = (0.032, 0.07, 0.08)
SWEEP_CLEARANCE = 0.015  # [m] the broom's bottom above the table while sweeping
HOVER_CLEARANCE = 0.11  # [m] ... and while hovering (MOVE)
BEHIND = 0.08  # [m] where SWEEP sets the broom down behind a cube: its head clears a turned cube's corner
PAN_AHEAD = 0.06  # [m] the wedge's tip this far in front of the cube's centre at MOVE
DUMP_RIM = (-0.42, 0.5, 0.31)  # where the rim is held while the dustpan tips, its mouth toward -x
DUMP_TILT = math.radians(65)
LIFT_Z = 0.45  # [m] Alice's tcp height carrying the dustpan to the bin
ALICE_QUAT = (0.0, 0.0, 0.0, 1.0)  # Alice's home orientation: pointing down, fingers along x
BOB_QUAT = (1.0, 0.0, 0.0, 0.0)  # Bob's home orientation: pointing down
READY_TOL = 0.03  # [m] a tcp this near its MOVE pose for a cube is at that cube
IN_FRONT_DZ = 0.1  # facts 6.7: cubes within this height of a tool's reference site are "in front of" it
PAN_FRICTION = 1.0  # the dustpan floor's (facts: 2, which holds a cube up to 63 degrees of tilt)
STEP_LEN = 0.04  # [m] spacing of the waypoints of a straight push or tilt


def yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    """The quaternion of a turn by `yaw` about z."""
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


PAN_IN_TCP = yaw_quat(-math.pi / 2)  # the mouth (local x) along the tcp's -y: world +y at Alice's home
BROOM_IN_TCP = yaw_quat(math.pi / 2)  # the head's width (local y) along world x at Bob's home


def tool_offset(local: Point, quat_tcp: tuple[float, ...], grasp: Point) -> np.ndarray:
    """A point of a tool (its own frame) in the tcp frame, the tool held at its point `grasp`."""
    return rot(quat_tcp, tuple(np.subtract(local, grasp)))


def rot(quat: tuple[float, ...] | np.ndarray, v: Point) -> np.ndarray:
    """`v` turned by `quat`."""
    q = np.array(quat, float)
    p = quat_mul(quat_mul(q, np.array([0.0, *v])), q * np.array([1, -1, -1, -1]))
    return p[1:]


PAN_ORIGIN_TCP = tool_offset((0.0, 0.0, 0.0), PAN_IN_TCP, PAN_GRASP)
PAN_RIM_TCP = tool_offset(PAN_RIM, PAN_IN_TCP, PAN_GRASP)
BROOM_BOTTOM_TCP = np.array([0.0, 0.0, -BROOM_BOTTOM])
ALICE_MOVE_Z = TABLE_TOP_Z + PAN_HOVER + 2 * PAN_FLOOR_HALF[2] - PAN_ORIGIN_TCP[2]
SWEEP_Z = TABLE_TOP_Z + SWEEP_CLEARANCE + BROOM_BOTTOM
HOVER_Z = TABLE_TOP_Z + HOVER_CLEARANCE + BROOM_BOTTOM


def world(p_ee: np.ndarray, quat: tuple[float, ...], p_tcp: np.ndarray) -> np.ndarray:
    """A point given in the tcp frame, in the world."""
    return np.asarray(p_ee, float) + rot(quat, tuple(p_tcp))


def tilted(theta: float) -> tuple[float, float, float, float]:
    """Alice's orientation at the bin: the dustpan's mouth turned to face -x (the bin, from its right), then
    down by `theta` about world y."""
    yaw = np.array(yaw_quat(math.pi / 2))
    tilt = np.array([math.cos(-theta / 2), 0.0, math.sin(-theta / 2), 0.0])
    w, x, y, z = (float(v) for v in quat_mul(tilt, quat_mul(yaw, np.array(ALICE_QUAT))))
    return (w, x, y, z)


def pt(p: np.ndarray | tuple) -> Point:
    """A point rounded to 0.1 mm, as plans and targets carry it."""
    x, y, z = (round(float(v), 4) for v in p)
    return (x, y, z)


def in_bin(p: Point | np.ndarray) -> bool:
    """Within the success radius of the bin floor's centre."""
    return math.dist(tuple(float(v) for v in p), BIN_BOTTOM) <= SUCCESS_RADIUS


def line(a: Point, b: Point) -> tuple[Point, ...]:
    """Points every STEP_LEN strictly between a and b: a push stays on its straight line."""
    n = max(1, int(math.dist(a, b) / STEP_LEN))
    return tuple(pt(np.array(a) + (np.array(b) - np.array(a)) * k / n) for k in range(1, n))


def state_rim(state: SceneState) -> np.ndarray:
    """The dustpan's rim (its floor's front edge) in the world, from the dustpan's pose."""
    o = state.objects["dustpan"]
    return o.position + rot(tuple(o.quat), PAN_RIM)


def where(state: SceneState, cube: str) -> str:
    """"dustpan", "trash_bin", "table", or "lost" (fallen off the table)."""
    o = state.objects[cube]
    if in_bin(o.position) or "trash_bin" in o.touching:
        return "trash_bin"
    if "dustpan" in o.touching and "table" not in o.touching:
        return "dustpan"
    return "table" if o.position[2] > TABLE_TOP_Z else "lost"


def move_target(state: SceneState, agent: str, cube: str) -> Point:
    """The tcp position of a MOVE to `cube`: Alice's dustpan wedge PAN_AHEAD in front of it, Bob's broom
    hovering BEHIND it."""
    x, y, _ = state.objects[cube].position
    if agent == "Alice":
        tip = rot(ALICE_QUAT, tuple(PAN_RIM_TCP))[1] + PAN_WEDGE
        return pt((x, y - PAN_AHEAD - tip, ALICE_MOVE_Z))
    return pt((x, y + BEHIND, HOVER_Z))


def at_cube(state: SceneState, agent: str, cube: str) -> bool:
    """The agent's tcp is within READY_TOL of its MOVE pose for `cube`."""
    return math.dist(state.ee[agent][0], move_target(state, agent, cube)) < READY_TOL


def tool_site(state: SceneState, agent: str) -> np.ndarray:
    """The tool's reference site (facts 6.7: dustpan_rim, broom_bottom), its tool as at the home
    orientation."""
    if agent == "Alice":
        return world(state.ee[agent][0], ALICE_QUAT, PAN_RIM_TCP)
    return world(state.ee[agent][0], BOB_QUAT, BROOM_BOTTOM_TCP)
