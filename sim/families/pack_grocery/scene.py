"""Pack Grocery's scene: the bin and the six items built into the MjSpec, and the seeded MeCoBench sampler."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.families.common import add_free_object
from sim.families.pack_grocery.layout import (
    BIN_CENTRE,
    BIN_FLOOR_HALF,
    BIN_OUTER_HALF,
    GRID,
    GRID_HALF,
    ITEMS,
    SLOTS,
    footprint_overlap,
)
from sim.scene import TABLE_TOP_Z
from sim.task import ObjectPose, TaskSpec


def build(spec: mujoco.MjSpec) -> None:
    """The bin (floor body "bin" with the slot sites, walls body "bin_walls") and every item on its free joint."""
    box = mujoco.mjtGeom.mjGEOM_BOX
    wood = [0.78, 0.62, 0.42, 1]
    floor = spec.worldbody.add_body(name="bin", pos=list(BIN_CENTRE))
    floor.add_geom(type=box, size=list(BIN_FLOOR_HALF), rgba=wood, friction=[1, 0.005, 0.0001])
    walls = spec.worldbody.add_body(name="bin_walls", pos=list(BIN_CENTRE))
    for pos, size in (([0, -0.2, 0.03], [0.35, 0.01, 0.06]), ([0, 0.2, 0.03], [0.35, 0.01, 0.06]),
                      ([-0.35, 0, 0.03], [0.01, 0.2, 0.06]), ([0.35, 0, 0.03], [0.01, 0.2, 0.06])):
        walls.add_geom(type=box, pos=pos, size=size, rgba=[0.70, 0.55, 0.36, 1])
    for name, slot in SLOTS.items():
        floor.add_site(name=name, pos=[slot[0] - BIN_CENTRE[0], slot[1] - BIN_CENTRE[1], slot[2] - BIN_CENTRE[2]],
                       size=[0.01, 0, 0], rgba=[1, 1, 1, 0.3], group=4)
    colours = {"apple": [0.85, 0.1, 0.1, 1], "banana": [0.95, 0.85, 0.1, 1], "milk": [0.95, 0.95, 0.95, 1],
               "soda_can": [0.8, 0.05, 0.1, 1], "bread": [0.72, 0.48, 0.22, 1], "cereal": [0.95, 0.5, 0.1, 1]}
    for k, (name, (half, mass)) in enumerate(ITEMS.items()):
        pos = [-1.2 + 0.2 * k, -0.6, 1.0]
        visible = dict(type=box, size=list(half), mass=mass, rgba=colours[name])
        hidden = dict(type=box, size=list(half), mass=mass, rgba=[1, 1, 1, 0], group=3)
        if name == "apple":
            add_free_object(spec, name, pos, [hidden],
                            [dict(type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.043, 0, 0], rgba=colours[name])])
        elif name == "banana":
            add_free_object(spec, name, pos, [hidden],
                            [dict(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.022, 0.07, 0],
                                  quat=[0.7071068, 0, 0.7071068, 0], rgba=colours[name])])
        elif name == "soda_can":
            add_free_object(spec, name, pos, [dict(type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.037, 0.06, 0],
                                                   mass=mass, rgba=colours[name])])
        elif name == "milk":
            add_free_object(spec, name, pos, [visible],
                            [dict(type=box, size=[0.036, 0.036, 0.015], pos=[0, 0, 0.11],
                                  rgba=[0.2, 0.4, 0.9, 1])])
        else:
            add_free_object(spec, name, pos, [visible])


def sample(family: str, seed: int) -> TaskSpec:
    """Each item in its own GRID cell at a random yaw, clear of the bin and of the items placed before it."""
    rng = np.random.default_rng(seed)
    cells = rng.choice(len(GRID), size=len(ITEMS), replace=False)
    objects: dict[str, ObjectPose] = {}
    for (name, (half, _)), cell in zip(ITEMS.items(), cells, strict=True):
        cx, cy = GRID[int(cell)]
        for _ in range(30):
            x = float(rng.uniform(cx - GRID_HALF[0], cx + GRID_HALF[0]))
            y = float(rng.uniform(cy - GRID_HALF[1], cy + GRID_HALF[1]))
            yaw = float(rng.uniform(0, 2 * math.pi))
            clear_of_bin = not footprint_overlap((x, y), yaw, half, BIN_CENTRE, 0.0, BIN_OUTER_HALF)
            if clear_of_bin and not any(footprint_overlap((x, y), yaw, half, o.position, o.yaw, ITEMS[n][0])
                                        for n, o in objects.items()):
                break
        objects[name] = ObjectPose((x, y, TABLE_TOP_Z + half[2]), yaw)
    return TaskSpec(family, objects, seed=seed)
