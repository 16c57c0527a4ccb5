"""Sort Cubes' scene: the panels, plates and three cubes built into the MjSpec, and the seeded samplers
(MeCoBench's regions, RoCoBench's far lists)."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.families.common import add_free_object
from sim.families.sort_cubes.layout import (
    CUBE_HEIGHT,
    FAR,
    LINE_Y,
    PANEL_X,
    PANELS,
    PLATE_COLOUR,
    PLATE_HALF,
    PLATE_TOP_Z,
    REGION_X,
    REGION_Y,
    TARGET_PANELS,
    support_top,
)
from sim.scene import TABLE_TOP_Z
from sim.task import ObjectPose, TaskSpec


def _polygon_vertices(radius: float, half_h: float, sides: int) -> list[float]:
    verts = []
    for z in (-half_h, half_h):
        for k in range(sides):
            a = 2 * math.pi * k / sides + math.pi / 2
            verts += [radius * math.cos(a), radius * math.sin(a), z]
    return verts


def _trapezoid_vertices() -> list[float]:
    verts = []
    for y in (-0.06, 0.06):
        verts += [-0.04, y, -0.035, 0.04, y, -0.035, 0.022, y, 0.035, -0.022, y, 0.035]
    return verts


def build(spec: mujoco.MjSpec) -> None:
    """The 7 panels (plates on the targets, flat pads elsewhere) and the three cubes, parked off the table."""
    for panel, x in PANEL_X.items():
        body = spec.worldbody.add_body(name=panel, pos=[x, LINE_Y, PLATE_TOP_Z - PLATE_HALF[2]])
        if panel in TARGET_PANELS:
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=list(PLATE_HALF), rgba=list(PLATE_COLOUR[panel]))
        else:
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.1, 0.1, 0.001],
                          pos=[0, 0, TABLE_TOP_Z - (PLATE_TOP_Z - PLATE_HALF[2]) + 0.001],
                          rgba=[0.85, 0.85, 0.85, 1], contype=0, conaffinity=0)
    spec.add_mesh(name="pink_polygon_mesh", uservert=_polygon_vertices(0.042, 0.0525, 5))
    spec.add_mesh(name="yellow_trapezoid_mesh", uservert=_trapezoid_vertices())
    box, mesh = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_MESH
    add_free_object(spec, "blue_square", [-2, 0, 1], [dict(type=box, size=[0.04, 0.04, 0.04], density=1000,
                                                           rgba=[0.1, 0.35, 0.85, 1])])
    add_free_object(spec, "pink_polygon", [-2, 0.3, 1], [dict(type=mesh, meshname="pink_polygon_mesh",
                                                              mass=0.231, rgba=[0.95, 0.45, 0.7, 1])])
    add_free_object(spec, "yellow_trapezoid", [-2, 0.6, 1],
                    [dict(type=box, size=[0.04, 0.06, 0.035], mass=0.672, rgba=[1, 1, 0, 0], group=3)],
                    [dict(type=mesh, meshname="yellow_trapezoid_mesh", rgba=[0.95, 0.8, 0.1, 1])])


def sample(name: str, cubes: tuple[str, ...], seed: int) -> TaskSpec:
    """MeCoBench: the cubes in three of the four regions, each at a random position and yaw inside its own."""
    rng = np.random.default_rng(seed)
    regions = [str(r) for r in rng.permutation(list(REGION_X))[:len(cubes)]]
    objects = {}
    for cube, region in zip(cubes, regions, strict=True):
        x, y = rng.uniform(*REGION_X[region]), rng.uniform(*REGION_Y)
        yaw = float(rng.uniform(0, 2 * math.pi))
        objects[cube] = ObjectPose((float(x), float(y), TABLE_TOP_Z + CUBE_HEIGHT[cube] / 2), yaw)
    return TaskSpec(name, objects, seed=seed)


def sample_rocobench(name: str, cubes: tuple[str, ...], seed: int) -> TaskSpec:
    """RoCoBench: each cube at the centre of a free panel of its far list (facts 5.4), at a random yaw."""
    rng = np.random.default_rng(seed)
    free = set(PANELS)
    objects = {}
    for cube in cubes:
        options = [p for p in FAR[cube] if p in free]
        panel = options[int(rng.integers(len(options)))]
        free.discard(panel)
        yaw = float(rng.uniform(0, 2 * math.pi))
        z = support_top(panel) + CUBE_HEIGHT[cube] / 2
        objects[cube] = ObjectPose((PANEL_X[panel], LINE_Y, z), yaw)
    return TaskSpec(name, objects, seed=seed)
