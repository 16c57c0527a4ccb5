"""Move Rope's scene: the groove, the wall and the 25-link rope built into the MjSpec, the seeded samplers, and
the push that curves the rope at reset."""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from sim.families.move_rope.layout import (
    ENDS,
    GROOVE,
    GROOVE_ENDS,
    GROOVE_WALLS,
    LINK_MASS,
    LINK_RADIUS,
    LINKS,
    PUSH_FORCES,
    PUSH_LINKS,
    PUSH_STEPS,
    REST_SPEED,
    REST_STEPS,
    SETTLE_STEPS,
    SPACING,
    TABLE_EDGES_Y,
    WALL_HALF,
    WALL_Z,
    link_name,
)
from sim.task import ObjectPose, TaskSpec


def draw_scene(rng: np.random.Generator) -> tuple[ObjectPose, tuple[int, float], ObjectPose]:
    """The facts' draws in their order (3.4): rope position and yaw, the pushed link and its force, the wall."""
    x, y, z = (float(v) for v in rng.uniform((-1.3, 0.45, 0.2), (-1.2, 0.6, 0.2)))
    yaw = float(rng.uniform(-math.pi / 6, math.pi / 6))
    if abs(yaw) > 0.3:
        x = -1.1
    # A deliberate fix of the facts' sampler: a rope whose far end would lie past the table's back or front edge
    # (root y 0.6 and yaw pi/6 reach y 0.96; y 0.45 and -pi/6, 0.09) is moved across until that end lies 4 cm
    # inside it; a hanging end cannot be grasped from above without the fingers meeting the table's edge.
    y_far = y + (LINKS - 1) * SPACING * math.sin(yaw)
    y -= max(0.0, y_far - TABLE_EDGES_Y[1]) - max(0.0, TABLE_EDGES_Y[0] - y_far)
    link = int(rng.integers(PUSH_LINKS[0], PUSH_LINKS[1] + 1))
    force = float(rng.uniform(*PUSH_FORCES))
    wx, wz = float(rng.uniform(-0.15, 0.0)), float(rng.uniform(0.20, 0.30))
    wall_yaw = float(rng.uniform(-math.pi / 5, math.pi / 5))
    return ObjectPose((x, y, z), yaw), (link, force), ObjectPose((wx, 0.5, wz), wall_yaw)


def draw_mecobench(rng: np.random.Generator) -> tuple[ObjectPose, tuple[int, float], ObjectPose]:
    """MeCoBench's rope and wall "within a predefined range" (appendix): the facts' draws, with the wall's
    height anywhere in WALL_Z."""
    rope, push, wall = draw_scene(rng)
    x, y, _ = wall.position
    return rope, push, ObjectPose((x, y, float(rng.uniform(*WALL_Z))), wall.yaw)


def task(family: str, seed: int, rope: ObjectPose, push: tuple[int, float], wall: ObjectPose) -> TaskSpec:
    """The drawn poses as a task; the push is stated, since the rope's pose alone does not say its shape."""
    link, force = push
    return TaskSpec(family, {"rope": rope}, {"obstacle_wall": wall}, seed=seed,
                    params={"push_link": link, "push_force": force})


def sample(family: str, seed: int) -> TaskSpec:
    """MeCoBench: a lower wall as well (draw_mecobench)."""
    return task(family, seed, *draw_mecobench(np.random.default_rng(seed)))


def sample_rocobench(family: str, seed: int) -> TaskSpec:
    """RoCoBench: the facts' ranges and draw order (draw_scene)."""
    return task(family, seed, *draw_scene(np.random.default_rng(seed)))


def build(spec: mujoco.MjSpec) -> None:
    """The groove (floor and two side walls), the wall as a mocap body, and the rope as a chain of capsules."""
    box, capsule = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CAPSULE
    grey = [0.15, 0.15, 0.15, 1]
    floor = spec.worldbody.add_body(name="groove_bottom", pos=list(GROOVE))
    floor.add_geom(type=box, size=[0.45, 0.08, 0.03], rgba=grey, friction=[1, 0.005, 0.0001])
    # One body per side wall: MuJoCo 4's mid-phase of a body with several geoms skips pairs whose geom contact
    # bits were changed after compiling, as the twin's ghosting of a held rope does (measured: a ghosted rope
    # passed through both walls of one two-geom body, and is stopped by each one-geom body).
    for side, dy in zip(GROOVE_WALLS, (-0.10, 0.10), strict=True):
        wall = spec.worldbody.add_body(name=side, pos=[GROOVE[0], GROOVE[1] + dy, GROOVE[2]])
        wall.add_geom(type=box, size=[0.45, 0.06, 0.08], rgba=[0.25, 0.25, 0.25, 1], friction=[1, 0.005, 0.0001])
    for name, pos in GROOVE_ENDS.items():
        floor.add_site(name=name, pos=[pos[0] - GROOVE[0], pos[1] - GROOVE[1], pos[2] - GROOVE[2]],
                       size=[0.01, 0, 0], rgba=[1, 1, 1, 0.3], group=4)
    wall = spec.worldbody.add_body(name="obstacle_wall", pos=[-0.075, 0.5, 0.25], mocap=True)
    wall.add_geom(type=box, size=list(WALL_HALF), rgba=[0.55, 0.55, 0.58, 1])
    red = [0.78, 0.215, 0.184, 1]
    body = spec.worldbody.add_body(name="rope", pos=[-1.0, 0.5, 0.2])
    body.add_freejoint(name="rope")
    for i in range(LINKS):
        if i > 0:
            body = body.add_body(name=link_name(i), pos=[SPACING, 0, 0])
            body.add_joint(name=f"rope_ball{i}", type=mujoco.mjtJoint.mjJNT_BALL, pos=[-SPACING / 2, 0, 0],
                           damping=0.005, armature=0.01)
        body.add_geom(type=capsule, size=[LINK_RADIUS, SPACING / 2, 0], quat=[0.7071068, 0, 0.7071068, 0],
                      mass=LINK_MASS, friction=[0.1, 0.005, 0.0001], condim=1, rgba=red)
        if i in (0, LINKS - 1):
            body.add_body(name=ENDS[0] if i == 0 else ENDS[1])


def shape_at_reset(model: mujoco.MjModel, data: mujoco.MjData, params: Mapping[str, float]) -> int:
    """Facts 3.4 step 5: push one link up (the task's push), then let the rope settle; returns the steps."""
    link, force = int(params["push_link"]), params["push_force"]
    body = model.body(link_name(link)).id
    data.xfrc_applied[body, 2] = force
    for _ in range(PUSH_STEPS):
        mujoco.mj_step(model, data)
    data.xfrc_applied[body, 2] = 0.0
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(model, data)
    # Then until every link rests (the twin's own settling looks at the root's free joint only).
    root = model.body("rope")
    dofs = slice(int(root.dofadr[0]), int(root.dofadr[0]) + 6 + 3 * (LINKS - 1))  # free joint, then ball joints
    steps = PUSH_STEPS + SETTLE_STEPS
    while steps < PUSH_STEPS + SETTLE_STEPS + REST_STEPS and np.abs(data.qvel[dofs]).max() > REST_SPEED:
        for _ in range(10):
            mujoco.mj_step(model, data)
        steps += 10
    return steps
