"""Arrange Cabinet's cell as numbers: the cabinet's panels, doors and hinges, the mug, the cup and their coasters,
the goals and the two regions."""

from __future__ import annotations

import math

import numpy as np

from sim.plan import Point
from sim.scene import TABLE_TOP_Z
from sim.state import SceneState

CABINET_XY = (-0.7, 0.5)
CABINET_Z = (0.47, 0.70)  # RoCoBench's height range (facts 7.4, step 1)
CABINET_YAW = (0.45 * math.pi, 0.55 * math.pi)  # and yaw range (step 2)
# MeCoBench (paper, appendix "Arrange Cabinet"): the cabinet stays where it is, at the middle of RoCoBench's
# yaw range and this height, and the mug and cup lie at random inside it, each at its facts offset moved by up
# to ITEM_SPREAD [m, world] (x: toward the doors' side, into the cabinet; y: along its shelves).
CABINET_HEIGHT, CABINET_FIXED_YAW = 0.55, 0.5 * math.pi
ITEM_SPREAD = {"x": (-0.04, 0.02), "y": (-0.12, 0.12)}
# Cabinet panels in its local frame (facts 7.2): (centre, half extents).
PANELS = (((-0.34, 0.0, 0.0), (0.01, 0.20, 0.30)), ((0.34, 0.0, 0.0), (0.01, 0.20, 0.30)),
          ((0.0, 0.0, 0.30), (0.35, 0.20, 0.015)), ((0.0, 0.0, -0.30), (0.35, 0.20, 0.015)),
          ((0.0, 0.19, 0.0), (0.33, 0.015, 0.30)), ((0.0, 0.0, 0.0), (0.33, 0.20, 0.015)))
SHELF_TOP, BOTTOM_TOP = 0.015, -0.285  # [m] above the cabinet origin
DOORS = ("left_door_handle", "right_door_handle")
ALIASES = {"left_door": DOORS[0], "right_door": DOORS[1]}
SIDE = {DOORS[0]: -1.0, DOORS[1]: 1.0}  # local x of the hinge, and the sign of the leaf's extent (mirrored)
HINGE_Y = -0.20
LEAF = ((0.17, -0.02, 0.0), (0.16, 0.015, 0.30))  # left door; the right one mirrored in x
HANDLE = (0.23, -0.08, 0.0)
STANDOFF_Y = -0.0575  # [m] between the leaf's face (-0.035) and the bar (-0.08)
GRIP = {DOORS[0]: (0.23, -0.09, 0.0), DOORS[1]: (-0.23, -0.10, 0.0)}  # handle grasp sites (door frame)
HINGE_RANGE = {DOORS[0]: (-2.6, 0.0), DOORS[1]: (0.0, 2.6)}
OPEN_ANGLE = {DOORS[0]: -2.5, DOORS[1]: 2.5}
OPEN_BEYOND = 2.0  # [rad] facts 7.7: a door is open past this
DOOR_DAMPING = 100.0  # [N m s/rad] facts 7.2
OPEN_PHASES = 10
PRE_GRASP = 0.08  # [m] a gripper comes in along its approach axis from this far out
ITEMS = ("mug", "cup")
RADIUS = 0.05
HALF_H = {"mug": 0.065, "cup": 0.06}
MASS = {"mug": 0.379, "cup": 0.263}
ITEM_OFFSET = {"mug": (0.1, 0.0), "cup": (0.1, 0.15)}  # [m] from the cabinet origin, world frame (facts 7.4)
COASTERS = {"mug_coaster": (0.3, 0.35), "cup_coaster": (0.3, 0.65)}
COASTER_OF = {"mug": "mug_coaster", "cup": "cup_coaster"}
COASTER_HALF = (0.06, 0.06, 0.005)
COASTER_TOP = TABLE_TOP_Z + 2 * COASTER_HALF[2]
GOAL_OFFSET = (0.09, 0.0, 0.25)  # facts 7.3: goal = coaster centre + this
SUCCESS_RADIUS = 0.25
GRASP_DEPTH = {"ur5e_gripper": 0.03, "panda": 0.03, "ur5e_suction": -0.002}  # tcp inside the item's side [m]
LIFT = 0.02  # [m] an item is lifted off its shelf before it leaves the cabinet
DROP = 0.01  # [m] an item is released this far above its coaster
CHAD_RAIL = (-0.7, 1.3)  # [m] see README.md beside this file (Departures)
# Side grasps come from +x (facts 7.3), turned toward Chad's side for Chad by this yaw [rad] (README.md).
APPROACH_YAW = {("Chad", "mug"): math.radians(25), ("Chad", "cup"): math.radians(10)}
DOOR_AGENTS = {DOORS[0]: "Alice", DOORS[1]: "Bob"}
# Facts 7.1 (quirk 5, reproduced): Chad is told he can reach the right handle, but "Chad cannot reach door".
NO_DOORS = ("Chad",)
INSIDE = 0.35  # [m] facts 7.7: an item this near the cabinet origin is inside it
# The two regions of Pi (paper, appendix): inside the cabinet, wherever the sampler puts it, or on the table.
INSIDE_BOX = ((-0.95, 0.22, 0.15), (-0.45, 0.78, 1.05))
# The side grasp's tool orientation in a door's frame (and, after a quarter turn, in the world): z out of the
# door (local -y), x along it.
Q_SIDE = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)
Q_FLIP = (0.0, 0.0, 0.0, 1.0)  # half a turn about the approach axis (the tool's z)


def unalias(obj: str | None) -> str | None:
    """The name the rules and the twin know an object by: a door's handle for the door (ALIASES), else as given."""
    return ALIASES.get(obj, obj) if obj is not None else None


def rot(yaw: float, v: tuple[float, float, float]) -> np.ndarray:
    """`v` turned by `yaw` about the vertical: a gripper's pose carried along a door's arc."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def goal(item: str) -> np.ndarray:
    """Where an item counts as delivered (facts 7.3): its coaster's centre plus GOAL_OFFSET."""
    x, y = COASTERS[COASTER_OF[item]]
    return np.array([x + GOAL_OFFSET[0], y + GOAL_OFFSET[1], TABLE_TOP_Z + GOAL_OFFSET[2]])


def in_place(state: SceneState, item: str) -> bool:
    """An item let go within SUCCESS_RADIUS of its goal: success, and what the text calls "on its coaster"."""
    return state.holder(item) is None and float(np.linalg.norm(state.objects[item].position - goal(item))) \
        <= SUCCESS_RADIUS


def is_open(state: SceneState, door: str) -> bool:
    """A door turned past OPEN_BEYOND either way (facts 7.7)."""
    return abs(state.objects[door].angle or 0.0) > OPEN_BEYOND


def approach(agent: str, item: str) -> np.ndarray:
    """The horizontal unit vector from an item's axis toward the tool grasping it."""
    a = APPROACH_YAW.get((agent, item), 0.0)
    return np.array([math.cos(a), math.sin(a), 0.0])


def region_of(position: Point) -> str:
    """The region of Pi a position falls in: "cabinet" inside INSIDE_BOX, else "table"."""
    lo, hi = INSIDE_BOX
    return "cabinet" if all(lo[i] <= position[i] <= hi[i] for i in range(3)) else "table"
