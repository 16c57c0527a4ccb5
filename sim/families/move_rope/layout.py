"""Move Rope's cell: the rope's, groove's and wall's constants and the pure geometry on them."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sim.plan import Point
from sim.task import ObjectPose

LINKS = 25
SPACING = 0.03  # [m] between link centres: 0.72 m from the first to the last
LINK_RADIUS = 0.01
LINK_MASS = 0.01  # [kg]
ENDS = ("rope_front_end", "rope_back_end")  # the first and the last link's centre (CB0, CB24)
GROOVE = (0.6, 0.5, 0.16)  # groove body origin (facts 3.2)
GROOVE_WALLS = ("groove_wall_front", "groove_wall_back")
GROOVE_ENDS = {"groove_left_end": (0.2, 0.5, 0.36), "groove_right_end": (1.0, 0.5, 0.36)}
WALL_HALF = (0.03, 0.30, 0.08)
WALL_CLEARANCE = 0.1  # [m] the hands keep this far from the wall in planning (facts 3.2: pair margin 0.1)
SUCCESS_XY = 0.2  # [m]
HEIGHT_LIMITS = (0.25, 0.55)  # what the prompt asks the grippers to keep within (facts 3.7)
GRASP_LIFT = 0.012  # [m] end-effector site above a rope end's centre when grasping it (the fingers clear the table)
CARRY_OVER_WALL = 0.12  # [m] the expert's hands above the wall's top face (58 of 60 MeCoBench seeds solved)
CARRY_Z = 0.54  # [m] the expert's travel height with no wall: over the highest wall either sampler puts (0.42)
PUT_Z = 0.27  # [m] where an end is let go, above its groove end (the groove walls top at 0.24)
PUT_INSET = 0.07  # [m] the expert puts each end this far inside its groove end: the rope hangs slack (0.66 m)
PATH_POINTS = 5
TABLE_EDGES_Y = (0.14, 0.86)  # [m] the table's front and back edges (0.1, 0.9), 4 cm inside
HANGING_Z = 0.15  # [m] a rope end's centre below the table top: it hangs off the table
# Reset physics (facts 3.4, step 5): a push up on one link curves the rope, then it settles.
PUSH_STEPS, SETTLE_STEPS = 150, 350
REST_STEPS, REST_SPEED = 1000, 0.01  # at most 2 s more, until no rope joint moves faster [m/s, rad/s]
PUSH_LINKS, PUSH_FORCES = (8, 15), (1.0, 1.4)  # the links the sampler pushes, and its force range [N]
DEFAULT_PUSH = (12, 1.2)  # link, force [N] of a task that states neither
# MeCoBench's wall centre height (our reading of "within a predefined range"): top 0.23 to 0.42 m, RoCoBench's
# 0.28 to 0.38; the highest keeps the expert's carry (0.54) under the prompt's 0.55. The expert carries
# CARRY_OVER_WALL above the top, so a wall 2 cm higher than a cached task's cuts that task's carry paths (the
# hands keep WALL_CLEARANCE from it): the one way a rope task is dissimilar here. Its centre stays above the
# table top, as the service asks of every pose.
WALL_Z = (0.15, 0.34)
# A PATH point the stand-in moves into the wall: at the groove's centre line, within WALL_CLEARANCE of any sampled
# wall's top.
WALL_MISTAKE = ((-0.08, 0.5, 0.22), (-0.07, 0.5, 0.22))


def link_name(i: int) -> str:
    """The body name of link i: link 0 is the rope's root body, named like the rope."""
    return "rope" if i == 0 else f"rope_link{i}"


def wall_corners(pose: ObjectPose) -> tuple[Point, Point]:
    """The wall's front and back top sites (facts 3.2: local (0, -+0.30, +0.25)) in the world."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    x, y, z = pose.position
    return ((x + 0.3 * s, y - 0.3 * c, z + 0.25), (x - 0.3 * s, y + 0.3 * c, z + 0.25))


def put_point(groove_end: str, inset: float = PUT_INSET) -> Point:
    """Where an end is let go: inset inside its groove end (slack rope), at PUT_Z."""
    x, y, _ = GROOVE_ENDS[groove_end]
    return (x + (inset if x < GROOVE[0] else -inset), y, PUT_Z)


def grasp_point(end: Sequence[float] | np.ndarray) -> Point:
    """Where the end-effector site grasps a rope end at `end`: GRASP_LIFT above its centre (fingers clear the table)."""
    return (float(end[0]), float(end[1]), float(end[2] + GRASP_LIFT))
