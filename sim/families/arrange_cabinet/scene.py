"""Arrange Cabinet's scene: the cabinet with its hinged doors, the coasters, the mug and the cup in the MjSpec, and
the seeded samplers of MeCoBench and RoCoBench (facts 7.4)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.families.arrange_cabinet.layout import (
    BOTTOM_TOP,
    CABINET_FIXED_YAW,
    CABINET_HEIGHT,
    CABINET_XY,
    CABINET_YAW,
    CABINET_Z,
    COASTER_HALF,
    COASTERS,
    DOOR_DAMPING,
    DOORS,
    HALF_H,
    HANDLE,
    HINGE_RANGE,
    HINGE_Y,
    ITEM_OFFSET,
    ITEM_SPREAD,
    ITEMS,
    LEAF,
    MASS,
    PANELS,
    Q_SIDE,
    RADIUS,
    SHELF_TOP,
    SIDE,
    STANDOFF_Y,
)
from sim.geometry import quat_from_yaw
from sim.scene import TABLE_TOP_Z
from sim.task import ObjectPose, TaskSpec

WOOD = [0.93, 0.91, 0.86, 1]


def build(spec: mujoco.MjSpec) -> None:
    """The cabinet (a mocap body, its doors hinged children), the two coasters and the two free items."""
    box, cyl = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER
    cab = spec.worldbody.add_body(name="cabinet", pos=[*CABINET_XY, CABINET_Z[0]],
                                  quat=list(quat_from_yaw(math.pi / 2)), mocap=True)
    # One body per panel: MuJoCo's mid-phase of a body with several geoms misses pairs whose contact bits
    # changed after compiling, as the twin's ghosting of a grasped item does (measured: a ghosted cup fell
    # through a one-body cabinet's bottom panel).
    for i, (centre, half) in enumerate(PANELS):
        cab.add_body(name=f"cabinet_panel{i}", pos=list(centre)).add_geom(type=box, size=list(half), rgba=WOOD)
    for door in DOORS:
        s = SIDE[door]
        body = cab.add_body(name=door, pos=[0.34 * s, HINGE_Y, 0.0])
        lo, hi = HINGE_RANGE[door]
        body.add_joint(name=door, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1],
                       range=[math.degrees(lo), math.degrees(hi)], damping=DOOR_DAMPING)
        (lx, ly, lz), half = LEAF
        body.add_geom(type=box, size=list(half), pos=[-s * lx, ly, lz], mass=3.0, rgba=[0.80, 0.86, 0.90, 0.45])
        hx, hy, _ = HANDLE
        body.add_geom(type=cyl, size=[0.015, 0.25, 0], pos=[-s * hx, hy, 0.0], mass=0.1,
                      rgba=[0.35, 0.35, 0.38, 1])
        for z in (-0.08, 0.08):
            body.add_geom(type=cyl, size=[0.013, 0.0225, 0], pos=[-s * hx, STANDOFF_Y, z], quat=list(Q_SIDE),
                          mass=0.02, rgba=[0.35, 0.35, 0.38, 1])
    for name, (x, y) in COASTERS.items():
        coaster = spec.worldbody.add_body(name=name, pos=[x, y, TABLE_TOP_Z + COASTER_HALF[2]])
        rgba = [0.1, 0.35, 0.85, 1] if name == "mug_coaster" else [0.9, 0.8, 0.1, 1]
        coaster.add_geom(type=box, size=list(COASTER_HALF), rgba=rgba)
    for i, item in enumerate(ITEMS):
        body = spec.worldbody.add_body(name=item, pos=[-1.3, -0.6 + 0.2 * i, 1.0])
        body.add_freejoint(name=item)
        colour = [0.95, 0.95, 0.92, 1] if item == "mug" else [0.8, 0.7, 0.0, 1]
        h = HALF_H[item]
        handle = 0.03 if item == "mug" else 0.0
        body.add_geom(type=cyl, size=[RADIUS, h, 0], mass=MASS[item] - (0.03 if handle else 0.0), rgba=colour,
                      friction=[1, 0.005, 0.0001])
        if handle:
            body.add_geom(type=box, size=[0.008, 0.02, 0.035], pos=[0, RADIUS + 0.015, 0.005], mass=0.03,
                          rgba=colour, contype=0, conaffinity=0)


def sample(family: str, seed: int) -> TaskSpec:
    """MeCoBench: the cabinet fixed, the mug and the cup at random inside it."""
    rng = np.random.default_rng(seed)
    spread = {item: (rng.uniform(*ITEM_SPREAD["x"]), rng.uniform(*ITEM_SPREAD["y"])) for item in ITEMS}
    return _scene(family, seed, CABINET_HEIGHT, CABINET_FIXED_YAW, spread)


def sample_rocobench(family: str, seed: int) -> TaskSpec:
    """RoCoBench: the cabinet at a random height and yaw, the mug and cup at its facts offsets (facts 7.4)."""
    rng = np.random.default_rng(seed)
    z = float(rng.uniform(*CABINET_Z))
    yaw = float(rng.uniform(*CABINET_YAW))
    return _scene(family, seed, z, yaw, dict.fromkeys(ITEMS, (0.0, 0.0)))


def _scene(family: str, seed: int, z: float, yaw: float, spread: dict[str, tuple[float, float]]) -> TaskSpec:
    objects = {}
    for item in ITEMS:
        dx, dy = ITEM_OFFSET[item]
        support = SHELF_TOP if item == "mug" else BOTTOM_TOP
        objects[item] = ObjectPose((CABINET_XY[0] + dx + spread[item][0], CABINET_XY[1] + dy + spread[item][1],
                                    z + support + HALF_H[item] + 0.001))
    return TaskSpec(family, objects, {"cabinet": ObjectPose((*CABINET_XY, z), yaw)}, seed=seed)
