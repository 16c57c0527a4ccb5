"""Pack Grocery's cell: the bin, its slots, the items' sizes and where they lie, and the geometry on a state that
the rules, the expert and the scene text share."""

from __future__ import annotations

import math

import numpy as np

from sim.plan import Point
from sim.state import SceneState

BIN_CENTRE = (0.45, 0.5, 0.16)
BIN_FLOOR_HALF = (0.35, 0.20, 0.02)
BIN_WALL_TOP = 0.25
BIN_OUTER_HALF = (0.36, 0.21)
SLOTS = {f"bin_{row}_{col}": (BIN_CENTRE[0] + dx, BIN_CENTRE[1] + dy, 0.36)
         for row, dy in (("front", -0.085), ("back", 0.085))
         for col, dx in (("left", -0.2), ("middle", 0.0), ("right", 0.2))}
PLACE_LIFT = {"milk": 0.15, "cereal": 0.12}
GRID = [(x, y) for x in (-0.05, -0.25, -0.50, -0.75) for y in (0.4, 0.6)]
GRID_HALF = (0.05, 0.03)
# Collider half-extents of each item (x, y, z) in its own frame, and its mass [kg] (facts 2.3).
ITEMS = {
    "apple": ((0.04, 0.04, 0.04), 0.444),
    "banana": ((0.09, 0.022, 0.023), 0.111),
    "milk": ((0.035, 0.035, 0.12), 0.513),
    "soda_can": ((0.037, 0.037, 0.06), 0.258),
    "bread": ((0.044, 0.058, 0.042), 0.857),
    "cereal": ((0.06, 0.022, 0.09), 4.752),
}
SYMMETRY = {"apple": 4, "banana": 2, "milk": 4, "soda_can": 4, "bread": 2, "cereal": 2}
GRASP_DEPTH = 0.015  # [m] tcp below an item's top face
TRAVEL_Z = (0.5, 0.75)  # [m] range of the expert's travel height (robots stay below 0.8)
SUCCESS_RADIUS = 0.06
ALICE_SLOTS = ("bin_front_left", "bin_front_middle", "bin_front_right")
BOB_SLOTS = ("bin_back_middle", "bin_back_right", "bin_back_left")  # diagonal to Alice's, round by round
# The stand-in's bin-wall collision: a PATH point inside the wall on the robot's side, 8 cm below the wall
# top (the palm meets the wall even if the fingers straddle it), within the wall's length.
WALL_MISTAKE_Z = 0.17
WALL_MISTAKE_BOX = {agent: ((BIN_CENTRE[0] - 0.2, y, WALL_MISTAKE_Z), (BIN_CENTRE[0] + 0.2, y, WALL_MISTAKE_Z))
                    for agent, y in (("Alice", BIN_CENTRE[1] - BIN_FLOOR_HALF[1]),
                                     ("Bob", BIN_CENTRE[1] + BIN_FLOOR_HALF[1]))}


def footprint_overlap(p1: tuple, yaw1: float, half1: tuple, p2: tuple, yaw2: float, half2: tuple) -> bool:
    """Separating-axis test of two yawed rectangles on the table, with 1 cm of air between them."""
    def axes(yaw: float) -> list[np.ndarray]:
        return [np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])]

    d = np.array(p2[:2]) - np.array(p1[:2])
    a1, a2 = axes(yaw1), axes(yaw2)
    for axis in a1 + a2:
        r1 = sum(h * abs(float(ax @ axis)) for h, ax in zip(half1[:2], a1, strict=True))
        r2 = sum(h * abs(float(ax @ axis)) for h, ax in zip(half2[:2], a2, strict=True))
        if abs(float(d @ axis)) > r1 + r2 + 0.01:
            return False
    return True


def item_top(state: SceneState, item: str) -> np.ndarray:
    """The centre of an item's top face: what grasps, carry heights and the scene text start from."""
    o = state.objects[item]
    return o.position + np.array([0, 0, ITEMS[item][0][2]])


def grasp_point(state: SceneState, item: str) -> Point:
    """The tcp's grasp point, GRASP_DEPTH below the item's top face."""
    top = item_top(state, item)
    return (float(top[0]), float(top[1]), float(top[2] - GRASP_DEPTH))


def packed(state: SceneState, item: str) -> bool:
    """An item let go in the bin: touching it, or within SUCCESS_RADIUS of its centre."""
    o = state.objects[item]
    if state.holder(item) is not None:
        return False
    if o.touching & {"bin", "bin_walls"}:
        return True
    return math.hypot(o.position[0] - BIN_CENTRE[0], o.position[1] - BIN_CENTRE[1]) <= SUCCESS_RADIUS


def slot_of(state: SceneState, item: str) -> str:
    """The slot nearest to an item on the table plane."""
    p = state.objects[item].position
    return min(SLOTS, key=lambda s: (SLOTS[s][0] - p[0]) ** 2 + (SLOTS[s][1] - p[1]) ** 2)
