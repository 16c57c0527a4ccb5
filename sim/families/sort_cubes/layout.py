"""Sort Cubes' cell as numbers: the 7-panel line, the plates, the cubes, who reaches what, the regions Pi compares.
Pure geometry."""

from __future__ import annotations

import math

import numpy as np

from sim.plan import Point
from sim.scene import TABLE_TOP_Z
from sim.state import SceneState

LINE_Y = 0.5
PANEL_X = {"panel1": -1.12, "panel2": -0.8, "panel3": -0.4, "panel4": 0.0, "panel5": 0.4, "panel6": 0.8,
           "panel7": 1.2}
PANELS = tuple(PANEL_X)
PLATE_HALF = (0.14, 0.14, 0.02)
PLATE_TOP_Z = 0.18
PLATE_COLOUR = {"panel2": (0.003, 0.451, 0.698, 1), "panel4": (0.984, 0.686, 0.894, 1),
                "panel6": (0.8, 0.7, 0.0, 1)}
GOAL = {"blue_square": "panel2", "pink_polygon": "panel4", "yellow_trapezoid": "panel6"}
TARGET_PANELS = frozenset(GOAL.values())
PLATES = tuple(sorted(TARGET_PANELS, key=lambda p: PANEL_X[p]))  # left to right
# The far lists of facts 5.4: every cube starts away from its own plate.
FAR = {"blue_square": ("panel5", "panel7", "panel6"), "pink_polygon": ("panel1", "panel7", "panel2"),
       "yellow_trapezoid": ("panel1", "panel3", "panel2")}
CUBE_HEIGHT = {"blue_square": 0.08, "pink_polygon": 0.105, "yellow_trapezoid": 0.07}
SYMMETRY = {"blue_square": 4, "pink_polygon": 4, "yellow_trapezoid": 2}
REACH = {"Alice": ("panel1", "panel2", "panel3"), "Bob": ("panel3", "panel4", "panel5"),
         "Chad": ("panel5", "panel6", "panel7")}
# Shared panels: per-robot offsets so two robots never meet on one (facts 5.5).
SHARED_OFFSET = {("panel3", "Bob"): (-0.12, -0.1), ("panel3", None): (0.12, 0.1),
                 ("panel5", "Bob"): (0.12, -0.1), ("panel5", None): (-0.12, 0.1)}
GRASP_DEPTH = {"ur5e_gripper": 0.015, "panda": 0.015, "ur5e_suction": 0.0}  # tcp below the top face [m]
DROP_CLEARANCE = 0.03  # [m] a placed cube is released this far above its support
SUCCESS_RADIUS = 0.1
# MeCoBench's four regions between and beside the plates, named by the panel at their centre: where a cube's
# origin may be drawn [m] (the plates' edges at +-0.14 from their centres, a cube's half width and 2 cm kept clear;
# panel 1's and 7's outer edges inside Alice's and Chad's reach).
REGION_X = {"panel1": (-1.30, -1.02), "panel3": (-0.58, -0.22), "panel5": (0.22, 0.58), "panel7": (1.02, 1.32)}
REGION_Y = (0.40, 0.60)


def support_top(panel: str) -> float:
    """The height a cube on `panel` stands on: a plate's top, else the table's."""
    return PLATE_TOP_Z if panel in TARGET_PANELS else TABLE_TOP_Z


def region_of(position: Point | np.ndarray) -> str:
    """Pi's seven regions: a plate (its top, widened by a cube's half width), else the region between or
    beside the plates it falls in along the line, named by that region's panel."""
    x, y = float(position[0]), float(position[1])
    for plate in PLATES:
        if abs(x - PANEL_X[plate]) <= PLATE_HALF[0] + 0.04 and abs(y - LINE_Y) <= PLATE_HALF[1] + 0.04:
            return plate
    return next((region for region, plate in zip(REGION_X, PLATES, strict=False) if x < PANEL_X[plate]),
                "panel7")


def panel_of(state: SceneState, cube: str) -> str:
    """Where a cube is for the rules, the text and the expert: the plate it touches, else its region."""
    o = state.objects[cube]
    for p in TARGET_PANELS:
        if p in o.touching:
            return p
    return region_of(o.position)


def is_sorted(state: SceneState, cube: str, panel: str) -> bool:
    """The success rule for one cube: within SUCCESS_RADIUS of its plate's centre, or touching the plate."""
    o = state.objects[cube]
    return math.hypot(o.position[0] - PANEL_X[panel], o.position[1] - LINE_Y) <= SUCCESS_RADIUS \
        or panel in o.touching
