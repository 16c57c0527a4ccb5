"""Building one MuJoCo model for a family: the shared world (RoCoBench facts 1.1), the robots attached under
their agents' prefixes (on their rails or fixed), the family's fixed scene, objects and other movable bodies, and
one inactive weld per (movable body, robot)."""

from __future__ import annotations

import mujoco
import numpy as np

from sim.families.bodies import Welded
from sim.families.family import Family
from sim.geometry import mat_to_quat
from sim.robots import load_spec, robot_model

TABLE_TOP_Z = 0.15
TABLE_CENTRE = (0.0, 0.5, 0.10)
TABLE_HALF = (1.6, 0.4, 0.05)


def weld_name(obj: str, agent: str) -> str:
    return f"{obj}_{agent.lower()}"


def _add_world(spec: mujoco.MjSpec) -> None:
    spec.option.timestep = 0.002
    spec.visual.global_.offwidth = 1600
    spec.visual.global_.offheight = 1200
    spec.visual.headlight.diffuse = [0.6, 0.6, 0.6]
    spec.visual.headlight.ambient = [0.15, 0.15, 0.15]
    spec.stat.center = [0.0, 0.5, 0.3]
    spec.stat.extent = 1.6
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX, builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     width=512, height=512, rgb1=[0.55, 0.68, 0.80], rgb2=[0.12, 0.14, 0.18])
    tex = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=300, height=300,
                           rgb1=[0.25, 0.27, 0.30], rgb2=[0.32, 0.34, 0.37])
    spec.add_material(name="floor", textures=["", tex.name], texrepeat=[8, 8], reflectance=0.1)
    world = spec.worldbody
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[4, 4, 0.05], pos=[0, 0.5, -0.5],
                   material="floor")
    world.add_light(name="top", pos=[0, 0.5, 2.5], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                    diffuse=[0.7, 0.7, 0.7])
    table = world.add_body(name="table", pos=list(TABLE_CENTRE))
    table.add_geom(name="table_top", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(TABLE_HALF),
                   rgba=[0.62, 0.50, 0.38, 1], friction=[1, 0.005, 0.0001])
    for x in (-1.5, 1.5):
        for y in (-0.3, 0.3):
            table.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.04, 0.04, 0.30], pos=[x, y, -0.35],
                           rgba=[0.45, 0.36, 0.28, 1], contype=0, conaffinity=0)
    # Invisible boundary walls keep dropped objects in the cell (facts 1.1).
    for name, pos, size in (("wall_left", [-1.63, 0.5, 1.0], [0.02, 1.6, 1.5]),
                            ("wall_right", [1.63, 0.5, 1.0], [0.02, 1.6, 1.5]),
                            ("wall_back", [0, 2.13, 1.0], [1.7, 0.02, 1.5]),
                            ("wall_front", [0, -1.13, 1.0], [1.7, 0.02, 1.5])):
        world.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, pos=pos, size=size, rgba=[1, 1, 1, 0],
                       group=4)
    cams = {
        "top_cam": ([0, 0.3, 2.6], [0, 0.55, 0]),
        "front": ([0.0, -1.9, 1.6], [0, 0.5, 0.2]),
        "back": ([0.0, 2.9, 1.6], [0, 0.5, 0.2]),
        "teaser": ([2.0, -1.2, 1.7], [0, 0.5, 0.2]),
    }
    for name, (pos, target) in cams.items():
        world.add_camera(name=name, pos=pos, quat=list(_look_at(pos, target)), fovy=45)


def _look_at(pos: list[float], target: list[float]) -> np.ndarray:
    """Orientation of a camera at `pos` looking at `target`: a camera looks along its -z axis."""
    z = np.asarray(pos, float) - np.asarray(target, float)
    z /= np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return mat_to_quat(np.column_stack([x, y, z]))


def _exclude_fixed_base(spec: mujoco.MjSpec, mount: mujoco.MjsBody) -> None:
    """A robot bolted to the table: its links before the first joint become part of the world, whose contacts
    with its children MuJoCo does not filter as it does a parent's; exclude them from the first moving links."""
    stack = [mount]
    while stack:
        body = stack.pop()
        for child in body.bodies:
            if child.joints:
                spec.add_exclude(bodyname1=body.name, bodyname2=child.name)
            else:
                stack.append(child)


def build_model(family: Family) -> mujoco.MjModel:
    """Compile the family's cell. Objects start at the positions `family.build` gives them; tasks move them."""
    spec = mujoco.MjSpec()
    _add_world(spec)
    for agent in family.agents:
        robot = load_spec(agent.robot, rail=agent.rail)
        frame = spec.worldbody.add_frame(pos=list(agent.mount))
        mount = frame.attach_body(robot.body("mount"), agent.prefix, "")
        if not agent.rail:
            _exclude_fixed_base(spec, mount)
        elif agent.rail_range is not None:
            rail_joint = robot_model(agent.robot).rail
            if rail_joint is None:
                raise TypeError(f"{agent.name}'s cell sets a rail travel, but robot {agent.robot} has no rail")
            rail = agent.prefix + rail_joint
            spec.joint(rail).range = list(agent.rail_range)
            spec.actuator(rail).ctrlrange = list(agent.rail_range)
    family.build(spec)
    solref = {b.name: b.solref for b in family.bodies if isinstance(b, Welded) and b.solref is not None}
    for obj in family.movable:
        for agent in family.agents:
            weld = spec.add_equality(name=weld_name(obj, agent.name), type=mujoco.mjtEq.mjEQ_WELD,
                                     objtype=mujoco.mjtObj.mjOBJ_BODY, name1=obj, name2=agent.prefix + "tcp",
                                     active=False)
            if obj in solref:
                weld.solref = list(solref[obj])
    return spec.compile()
