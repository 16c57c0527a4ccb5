"""Make Sandwich's scene: the cutting board, the faint panels and the foods built into the MjSpec, and the seeded
samplers, MeCoBench's (the paper's appendix) and RoCoBench's (facts 4.4)."""

from __future__ import annotations

import mujoco
import numpy as np

from sim.families.common import add_free_object
from sim.families.make_sandwich.layout import (
    BOARD,
    BOARD_CENTRE,
    BOARD_HALF,
    COLOUR,
    DISCS,
    FOODS,
    HALF,
    JITTER,
    LEFT,
    MASS,
    PANELS,
    RECIPES,
    RIGHT,
    recipe_text,
)
from sim.scene import TABLE_TOP_Z
from sim.task import ObjectPose, TaskSpec


def build(spec: mujoco.MjSpec) -> None:
    """The Sandwich table's friction, the board, the panels (drawn only) and the foods, parked off the table."""
    spec.geom("table_top").friction = [1, 0.5, 0.0001]  # facts 1.1: the Sandwich table
    box, cyl = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER
    board = spec.worldbody.add_body(name=BOARD, pos=list(BOARD_CENTRE))
    board.add_geom(type=box, size=list(BOARD_HALF), rgba=[0.72, 0.52, 0.32, 1], friction=[1, 0.5, 0.0001])
    for panel, (x, y) in PANELS.items():  # the sampling squares: non-colliding, drawn faintly on the table
        p = spec.worldbody.add_body(name=panel, pos=[x, y, TABLE_TOP_Z + 0.0005])
        p.add_geom(type=box, size=[0.05, 0.05, 0.0005], rgba=[0.85, 0.85, 0.85, 0.5], contype=0, conaffinity=0,
                   group=1)
    for i, food in enumerate(FOODS):
        half = list(HALF[food])
        mass = MASS.get(food, 0.144)
        round_food = food in DISCS
        collider = dict(type=box, size=half, mass=mass, friction=[1, 1, 0.1],
                        rgba=[1, 1, 1, 0] if round_food else list(COLOUR[food]), group=3 if round_food else 0)
        visuals = []
        if round_food:
            r, hh, offsets = DISCS[food]
            visuals = [dict(type=cyl, size=[r, hh, 0], pos=list(o), rgba=list(COLOUR[food])) for o in offsets]
        add_free_object(spec, food, [-2.0 + 0.3 * i, -0.8, 0.5], [collider], visuals)


def sample(family: str, seed: int) -> TaskSpec:
    """MeCoBench (paper, appendix "Make Sandwich"): each food on a random side, the left holding at most its
    six squares and the right its eight, on a random free square of its side, jittered; one of the four
    recipes as the facts list it (247 side assignments x 4 recipes: the paper's "nearly 1,000" scenarios)."""
    rng = np.random.default_rng(seed)
    left = rng.random(len(FOODS)) < 0.5
    while left.sum() > len(LEFT):  # the 9 of 256 assignments with 7 or 8 foods on the left: draw again
        left = rng.random(len(FOODS)) < 0.5
    lefts = iter(LEFT[i] for i in rng.permutation(len(LEFT)))
    rights = iter(RIGHT[i] for i in rng.permutation(len(RIGHT)))
    panels = [next(lefts) if on_left else next(rights) for on_left in left]
    name = tuple(RECIPES)[int(rng.integers(len(RECIPES)))]
    return TaskSpec(family, _on_panels(rng, panels), constraints=(recipe_text(name, RECIPES[name]),),
                    seed=seed)


def sample_rocobench(family: str, seed: int) -> TaskSpec:
    """RoCoBench (facts 4.4): 4 of the left squares, then 4 of the right ones; foods in order onto them,
    jittered; then the recipe and a shuffle of its middle items."""
    rng = np.random.default_rng(seed)
    left = [LEFT[i] for i in rng.choice(len(LEFT), 4, replace=False)]
    right = [RIGHT[i] for i in rng.choice(len(RIGHT), 4, replace=False)]
    objects = _on_panels(rng, left + right)
    name = tuple(RECIPES)[int(rng.integers(len(RECIPES)))]
    items = RECIPES[name]
    middle = [items[1:-1][i] for i in rng.permutation(len(items) - 2)]
    recipe = recipe_text(name, (items[0], *middle, items[-1]))
    return TaskSpec(family, objects, constraints=(recipe,), seed=seed)


def _on_panels(rng: np.random.Generator, panels: list[str]) -> dict[str, ObjectPose]:
    """The foods in order on `panels`, each jittered within its square."""
    objects = {}
    for food, panel in zip(FOODS, panels, strict=True):
        x, y = PANELS[panel]
        dx, dy = rng.uniform(-JITTER, JITTER, size=2)
        objects[food] = ObjectPose((x + float(dx), y + float(dy), TABLE_TOP_Z + HALF[food][2]), 0.0)
    return objects
