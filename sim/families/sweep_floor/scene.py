"""Sweep Floor's scene: the bin, the cubes and the two tools built into the MjSpec, and the seeded sampler."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.families.common import add_free_object
from sim.families.sweep_floor.layout import (
    BIN,
    BIN_FLOOR_HALF,
    BROOM_BOTTOM,
    BROOM_HEAD_HALF,
    CUBE_HALF,
    CUBE_RGBA,
    CUBES,
    PAN_FLOOR_HALF,
    PAN_FRICTION,
    PAN_GRASP,
    PAN_WALL_H,
    PAN_WEDGE,
    PANEL_HALF,
    PANEL_Y,
    PANELS_X,
    rot,
)
from sim.scene import TABLE_TOP_Z
from sim.task import ObjectPose, TaskSpec


def build(spec: mujoco.MjSpec) -> None:
    """The bin with its flared walls, the three cubes, the dustpan and the broom (free bodies the twin welds)."""
    box, mesh = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_MESH
    solid = dict(contype=3, conaffinity=3)  # the bits the twin gives world geoms, from compile on
    grey = [0.55, 0.56, 0.58, 1]
    trash = spec.worldbody.add_body(name="trash_bin", pos=[*BIN, 0.0])
    trash.add_geom(type=box, size=list(BIN_FLOOR_HALF), pos=[0, 0, 0.13], rgba=grey, **solid)
    # Flared walls: pivots 0.05 below each wall's centre (z 0.20), turned outward.
    for sign, axis, angle, half in ((-1, 0, 0.605, (0.13, 0.01, 0.07)), (1, 0, -0.605, (0.13, 0.01, 0.07)),
                                    (-1, 1, -0.485, (0.01, 0.15, 0.07)), (1, 1, 0.495, (0.01, 0.15, 0.07))):
        pivot = np.array([0.0, 0.0, 0.15])
        pivot[1 - axis] = sign * (0.18 if axis == 0 else 0.15)
        rot_axis = np.eye(3)[axis]
        quat = np.array([math.cos(angle / 2), *(rot_axis * math.sin(angle / 2))])
        centre = pivot + rot(tuple(quat), (0.0, 0.0, 0.05))
        wall = trash.add_body(pos=list(centre), quat=list(quat))
        wall.add_geom(type=box, size=list(half), rgba=grey, **solid)
    for name in CUBES:
        add_free_object(spec, name, [-1.2, -0.6 + 0.1 * CUBES.index(name), 1.0],
                        [dict(type=box, size=[CUBE_HALF] * 3, density=1000, rgba=list(CUBE_RGBA[name]),
                              **solid)])
    _build_dustpan(spec, box, mesh, solid)
    broom = spec.worldbody.add_body(name="broom", pos=[0.9, -0.6, 1.0])
    broom.add_freejoint(name="broom")
    wood = [0.76, 0.6, 0.42, 1]
    broom.add_geom(type=box, size=[0.013, 0.013, 0.2], pos=[0, 0, 0.1 - 0.2], density=800, rgba=wood,
                   friction=[0.95, 0.6, 0.1], **solid)
    broom.add_geom(type=box, size=list(BROOM_HEAD_HALF), pos=[0, 0, -BROOM_BOTTOM + BROOM_HEAD_HALF[2]],
                   density=800, rgba=[0.55, 0.4, 0.25, 1], friction=[0.95, 0.6, 0.1], **solid)


def _build_dustpan(spec: mujoco.MjSpec, box: int, mesh: int, solid: dict) -> None:
    """The dustpan: its floor, the mouth's wedge a pushed cube climbs, three walls and the handle Alice holds."""
    orange = [0.8, 0.47, 0.0, 1]
    fx, fy, fz = PAN_FLOOR_HALF
    verts = []
    for y in (-fy, fy):
        verts += [fx, y, 0.0, fx, y, -2 * fz, fx + PAN_WEDGE, y, -2 * fz]
    spec.add_mesh(name="dustpan_wedge", uservert=verts)
    pan = spec.worldbody.add_body(name="dustpan", pos=[0.6, -0.6, 1.0])
    pan.add_freejoint(name="dustpan")
    pan.add_geom(type=box, size=list(PAN_FLOOR_HALF), pos=[0, 0, -fz], density=1000,
                 friction=[PAN_FRICTION, 0.6, 0.1], rgba=orange, **solid)
    pan.add_geom(type=mesh, meshname="dustpan_wedge", density=1000, friction=[0.5, 0.005, 0.0001], rgba=orange,
                 **solid)
    wall = dict(density=800, friction=[0.95, 0.6, 0.1], rgba=[0.7, 0.4, 0.0, 1], **solid)
    pan.add_geom(type=box, size=[0.005, fy + 0.005, PAN_WALL_H], pos=[-fx - 0.005, 0, PAN_WALL_H - 2 * fz],
                 **wall)
    for side in (-1, 1):
        pan.add_geom(type=box, size=[fx, 0.005, PAN_WALL_H], pos=[0, side * (fy + 0.005), PAN_WALL_H - 2 * fz],
                     **wall)
    # The handle: from 1 cm inside the back wall to 1 cm past the point Alice's tcp holds.
    gx, _, gz = PAN_GRASP
    start, end = -fx + 0.01, gx - 0.01
    pan.add_geom(type=box, size=[(start - end) / 2, 0.012, 0.008], pos=[(start + end) / 2, 0, gz], density=800,
                 rgba=[0.25, 0.25, 0.25, 1], **solid)


def sample(seed: int, family: str) -> TaskSpec:
    """Facts 6.4: three of the four rectangles without replacement, then per cube x, y and yaw."""
    rng = np.random.default_rng(seed)
    panels = rng.choice(len(PANELS_X), size=len(CUBES), replace=False)
    objects = {}
    for cube, k in zip(CUBES, panels, strict=True):
        x = float(rng.uniform(PANELS_X[k] - PANEL_HALF[0], PANELS_X[k] + PANEL_HALF[0]))
        y = float(rng.uniform(PANEL_Y - PANEL_HALF[1], PANEL_Y + PANEL_HALF[1]))
        yaw = float(rng.uniform(0, 2 * math.pi))
        objects[cube] = ObjectPose((x, y, TABLE_TOP_Z + CUBE_HALF), yaw)
    return TaskSpec(family, objects, seed=seed)
