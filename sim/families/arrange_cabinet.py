"""Arrange Cabinet (RoCoBench task_cabinet; facts section 7): Alice and Bob open the two doors of a cabinet
and hold them open while Chad takes the mug and the cup out to their coasters. Low overlap: two regions.

Model choices the facts leave open, measured here:
- The cabinet is the task's obstacle `cabinet`, a mocap body (static in physics). MeCoBench's sampler (the
  default) keeps it at one pose and puts the mug and cup at random inside it; RoCoBench's (`rocobench`) places it
  at a random height and yaw with the items at fixed offsets (facts 7.4). Its doors are hinged child bodies
  named like the handles the LLM names (`left_door_handle`, `right_door_handle`), each a leaf, a vertical bar and
  two standoffs; the leaves are drawn as frosted glass so that renders show the mug and cup behind closed doors.
- Hinge damping 100 N m s/rad, the facts' value: the weld drags a door along at the planned speeds with the arm's
  tracking error under 0.01 rad (measured on seeds 0 and 5: the gripper ends 1.5 to 4 mm from the handle's site).
- The facts' object_sim meshes do not exist here: the mug is a cylinder (radius 0.05, 0.13 tall, 0.379 kg)
  with a visual box handle on its +y side, the cup a cylinder (radius 0.05, 0.12 tall, 0.263 kg); both are placed
  at the facts' x, y offsets from the cabinet, resting on the middle shelf and the bottom panel.
- Chad's rail travels [-0.7, 1.3] (the robot's own: [-0.5, 1.3]; facts 13: MeCo widens it to -1.5). Measured:
  from -0.5 Chad cannot reach seed 0's mug (IK fails at its pre-grasp, z 0.70); down to -0.85 his shoulder meets
  the open right door's lower edge at seed 2's cup. Side grasps come from +x as the facts' do (7.3), except Chad's,
  turned 25 degrees (mug) and 10 (cup) toward his side: from +x his arm met the open right door's edge (the cup)
  or fell short (a high mug) on seeds 0-7.
- OPEN is planned as OPEN_PHASES phases along the door's arc: each turns the gripper's pose about the hinge
  axis by an equal part of the way to OPEN_ANGLE (2.5 rad, inside the hinge's 2.6 limit; the facts' "open" is
  beyond 2), so a straight joint-space motion per phase keeps the gripper near the arc (measured: at most 2.6 to
  4.4 mm off its radius on seeds 0, 5, 9) and the collision checker turns the held door with it
  (sim/collision.py hinge_angle).
- A departure from the facts on purpose: RoCo whitelists every robot-cabinet contact in planning, so a closed
  door only blocks a PICK in physics. Here the doors are movable bodies the planner may not touch unless it
  grasps them, so a PICK of the mug behind a closed door fails validation (collision with the door).
- Side grasps keep the tool's x axis (finger opening) horizontal; the mug and cup are released 1 cm above their
  coasters, then the arm goes home (facts 8.2).
"""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np

from sim.families.bodies import Hinged
from sim.families.common import POINT, hand_rules
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase, PromptTexts, Target
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.geometry import compose, quat_from_yaw, quat_mul, quat_to_mat
from sim.plan import WAIT, Action, Point, Step
from sim.scene import TABLE_TOP_Z
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose, TaskSpec

CABINET_XY = (-0.7, 0.5)
CABINET_Z = (0.47, 0.70)  # RoCoBench's height range (facts 7.4, step 1)
CABINET_YAW = (0.45 * math.pi, 0.55 * math.pi)  # and yaw range (step 2)
# MeCoBench (paper, appendix "Arrange Cabinet"): the cabinet stays where it is, at the middle of RoCoBench's
# yaw range and this height, and the mug and cup lie at random inside it, each at its facts offset moved by up
# to ITEM_SPREAD [m, world] (x: toward the doors' side, into the cabinet; y: along its shelves).
CABINET_HEIGHT, CABINET_FIXED_YAW = 0.55, 0.5 * math.pi
ITEM_SPREAD = {"x": (-0.04, 0.02), "y": (-0.12, 0.12)}
WOOD = [0.93, 0.91, 0.86, 1]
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
CHAD_RAIL = (-0.7, 1.3)  # [m] see the module's docstring
# Side grasps come from +x (facts 7.3), turned toward Chad's side for Chad by this yaw [rad] (module docstring).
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
DOOR_LINE = re.compile(rf"(left|right) door is (open|closed), (\w+) is at {POINT}")
ITEM_LINE = re.compile(rf"^(mug|cup) is (inside cabinet|on its coaster|at {POINT})$")
GRIPPER_LINE = re.compile(r"^(\w+)'s gripper is at \((-?[\d.]+) (-?[\d.]+) (-?[\d.]+)\), holding (\w+)$")


def _rot(yaw: float, v: tuple[float, float, float]) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def _goal(item: str) -> np.ndarray:
    x, y = COASTERS[COASTER_OF[item]]
    return np.array([x + GOAL_OFFSET[0], y + GOAL_OFFSET[1], TABLE_TOP_Z + GOAL_OFFSET[2]])


def _in_place(state: SceneState, item: str) -> bool:
    return state.holder(item) is None and float(np.linalg.norm(state.objects[item].position - _goal(item))) \
        <= SUCCESS_RADIUS


def _is_open(state: SceneState, door: str) -> bool:
    return abs(state.objects[door].angle or 0.0) > OPEN_BEYOND


def _approach(agent: str, item: str) -> np.ndarray:
    """The horizontal unit vector from an item's axis toward the tool grasping it."""
    a = APPROACH_YAW.get((agent, item), 0.0)
    return np.array([math.cos(a), math.sin(a), 0.0])


def _side_quats(agent: str, item: str) -> tuple[tuple[float, ...], ...]:
    """The side grasp in the world (the tool's z along the approach), fingers opening horizontally either way."""
    q = quat_mul(quat_from_yaw(math.pi / 2 + APPROACH_YAW.get((agent, item), 0.0)), Q_SIDE)
    return (tuple(q), tuple(quat_mul(q, Q_FLIP)))


class ArrangeCabinet(Family):
    name = "arrange_cabinet"
    overlap = "low"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.1, -0.2, 0.10), (-1.3, -0.4, 0.16), (1.6, 1.5, 1.0)),
        AgentSpec("Bob", "panda", (-0.7, 1.3, 0.10), (-1.4, 0.0, 0.16), (1.4, 1.5, 1.0)),
        AgentSpec("Chad", "ur5e_suction", (0.6, 1.1, 0.10), (-1.4, 0.0, 0.16), (1.6, 1.5, 1.0),
                  rail_range=CHAD_RAIL),
    )
    objects = ITEMS
    bodies = (Hinged(DOORS[0], 0.0), Hinged(DOORS[1], 0.0))
    grammar = Grammar(verbs=("PICK", "PLACE", "OPEN", WAIT))
    # Calibrated with RoCo (Table 1's planner) on MeCoBench's scenes against Table 1's "w/o S-Planner" row
    # (DeepSeek-V3: 0.66), poor plans (a postponed round) at 0.1: fix rate 0.11 gave plain RoCo 24/30, 0.09 22/30;
    # the README's calibration table has the value below (meco standin calibrate).
    standin = StandinProfile(errors=ErrorModel(0.9, 0.08, 0.1),
                             mistakes=("forbidden_actor", "early_release", "missing_line"),
                             early_releases=dict.fromkeys(DOORS, ("OPEN", None)), forbidden={"Chad": (DOORS[1],)},
                             poor=("postponed",))
    support_bodies = ("table", "cabinet", "mug_coaster", "cup_coaster")
    obstacle_names = ("cabinet",)
    # A mug on the middle shelf of a cabinet at the sampler's highest (0.70) stands at z 0.78.
    workspace = ((-1.6, 0.1, 0.15), (1.6, 0.9, 0.80))
    # The paper: every two cabinet tasks are similar; the cabinet's pose is the S-Planner's to adapt to.
    obstacle_tolerance = math.inf
    memo = MemoDefaults(k=9, eps=0.05)
    texts = PromptTexts(
        task_context=(
            "[Task Description]\nThree robots, Alice, Bob and Chad, stand around a table with a cabinet on its "
            "left side. The cabinet has two doors; the mug is on its upper shelf and the cup on its lower shelf. "
            "Both doors must be opened and held open while the mug goes onto mug_coaster and the cup onto "
            "cup_coaster. Alice can reach left_door_handle, mug and cup; Bob can reach right_door_handle; Chad "
            "can reach right_door_handle, mug and cup."),
        action_options=(
            "[Action Options]\n1) PICK <left_door_handle or right_door_handle>: grasp a door's handle, only "
            "when your gripper is empty.\n2) OPEN <left_door_handle or right_door_handle>: swing open the door "
            "whose handle you hold; you keep holding it.\n3) PICK <mug or cup> PLACE <mug_coaster or "
            "cup_coaster>: take the object out of the cabinet and put it on a coaster, in one action.\n"
            "4) WAIT: do nothing this round; a robot holding a door keeps it open by WAITing."),
        output_example=(
            "NAME Alice ACTION PICK left_door_handle\nNAME Bob ACTION OPEN right_door_handle\n"
            "NAME Chad ACTION PICK mug PLACE mug_coaster"),
        agent_goals={"Alice": "open the left door and hold it open", "Bob": "open the right door and hold it open",
                     "Chad": "put the mug on mug_coaster and the cup on cup_coaster once both doors are open"},
        agent_note="At least one robot must act in every round; you can't all WAIT.",
    )

    def build(self, spec: mujoco.MjSpec) -> None:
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

    def sample(self, seed: int) -> TaskSpec:
        """MeCoBench: the cabinet fixed, the mug and the cup at random inside it."""
        rng = np.random.default_rng(seed)
        spread = {item: (rng.uniform(*ITEM_SPREAD["x"]), rng.uniform(*ITEM_SPREAD["y"])) for item in ITEMS}
        return self._scene(seed, CABINET_HEIGHT, CABINET_FIXED_YAW, spread)

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench: the cabinet at a random height and yaw, the mug and cup at its facts offsets (facts 7.4)."""
        rng = np.random.default_rng(seed)
        z = float(rng.uniform(*CABINET_Z))
        yaw = float(rng.uniform(*CABINET_YAW))
        return self._scene(seed, z, yaw, dict.fromkeys(ITEMS, (0.0, 0.0)))

    def _scene(self, seed: int, z: float, yaw: float, spread: dict[str, tuple[float, float]]) -> TaskSpec:
        objects = {}
        for item in ITEMS:
            dx, dy = ITEM_OFFSET[item]
            support = SHELF_TOP if item == "mug" else BOTTOM_TOP
            objects[item] = ObjectPose((CABINET_XY[0] + dx + spread[item][0], CABINET_XY[1] + dy + spread[item][1],
                                        z + support + HALF_H[item] + 0.001))
        return TaskSpec(self.name, objects, {"cabinet": ObjectPose((*CABINET_XY, z), yaw)}, seed=seed)

    def region_of(self, obj: str, position: Point) -> str:
        lo, hi = INSIDE_BOX
        return "cabinet" if all(lo[i] <= position[i] <= hi[i] for i in range(3)) else "table"

    def _handle(self, state: SceneState, door: str) -> np.ndarray:
        o = state.objects[door]
        return o.position + quat_to_mat(o.quat) @ np.array(GRIP[door])

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        """A handle's grasp site; an item's +x side at its middle height, less the depth the tool reaches in."""
        if obj in DOORS:
            return tuple(float(v) for v in self._handle(state, obj))
        p = state.objects[obj].position + (RADIUS - GRASP_DEPTH[self.agent(agent).robot]) * _approach(agent, obj)
        return (float(p[0]), float(p[1]), float(p[2]))

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        obj = ALIASES.get(action.obj, action.obj)
        if action.verb == "PICK" and obj in DOORS and not action.target:
            q_door = state.objects[obj].quat
            quats = tuple(tuple(quat_mul(q_door, q)) for q in (Q_SIDE, quat_mul(Q_SIDE, Q_FLIP)))
            grip = self._handle(state, obj)
            out = quat_to_mat(q_door) @ np.array([0.0, -1.0, 0.0])
            pre = Target(tuple(float(v) for v in grip + PRE_GRASP * out), quats)
            return [Phase(pre), Phase(Target(tuple(float(v) for v in grip), quats), grasp=obj)]
        if action.verb == "OPEN" and obj in DOORS:
            return self._open_phases(state, agent, obj)
        if action.verb == "PICK" and obj in ITEMS and action.target in COASTERS:
            quats = _side_quats(agent, obj)
            grip = np.array(self.grasp_point(state, agent, obj))
            pre = grip + PRE_GRASP * _approach(agent, obj)
            lifted = pre + np.array([0.0, 0.0, LIFT])
            x, y = COASTERS[action.target]
            z_centre = state.objects[obj].position[2]
            place = (x + (grip[0] - state.objects[obj].position[0]), y + (grip[1] - state.objects[obj].position[1]),
                     COASTER_TOP + HALF_H[obj] + DROP + (grip[2] - z_centre))
            return [Phase(Target(tuple(float(v) for v in pre), quats)),
                    Phase(Target(tuple(float(v) for v in grip), quats), grasp=obj),
                    Phase(Target(tuple(float(v) for v in lifted))),
                    Phase(Target(tuple(float(v) for v in place)), release=obj), Phase(home=True)]
        return []

    def _open_phases(self, state: SceneState, agent: str, door: str) -> list[Phase]:
        """The gripper's present pose turned about the door's hinge axis in equal parts up to OPEN_ANGLE: the
        weld keeps the pose it closed at, so the tool follows the door's arc exactly."""
        o = state.objects[door]
        axis_point = o.position
        turn = OPEN_ANGLE[door] - (o.angle or 0.0)
        p_ee, q_ee = state.ee[agent]
        out = []
        for k in range(1, OPEN_PHASES + 1):
            a = turn * k / OPEN_PHASES
            p = axis_point + _rot(a, tuple(p_ee - axis_point))
            q = quat_mul(quat_from_yaw(a), q_ee)
            out.append(Phase(Target(tuple(float(v) for v in p), (tuple(float(v) for v in q),))))
        return out

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        out = []
        acting = False
        rest: dict[str, Action] = {}
        for agent, act in step.actions.items():
            if act.verb == WAIT:
                continue
            acting = True
            obj = ALIASES.get(act.obj, act.obj)
            if act.verb == "OPEN":
                if obj not in DOORS:
                    out.append(f"{agent}'s ACTION is invalid: Only left_door and right_door can be opened.")
                elif agent in NO_DOORS:
                    out.append(f"{agent} cannot reach door")
                elif state.held.get(agent) != obj:
                    out.append(f"{agent} is not holding {obj}, it must first PICK it.")
                continue
            if obj in DOORS:
                if agent in NO_DOORS:
                    out.append(f"{agent} cannot reach door")
                elif act.verb != "PICK" or act.target:
                    out.append(f"{agent}'s ACTION is invalid: a door handle can only be PICKed or OPENed")
            elif act.verb in ("PICK", "PLACE") and obj in ITEMS and (act.verb != "PICK" or not act.target):
                out.append(f"{agent}'s ACTION must contain both PICK and PLACE")
                continue
            elif act.verb == "PICK" and act.target and act.target not in COASTERS:
                out.append(f"{agent}'s ACTION is invalid, {act.target} is not a coaster (mug_coaster, cup_coaster)")
            rest[agent] = Action(act.verb, obj, act.target)
        out += hand_rules(state, Step(rest), self.movable)
        if not acting:
            out.append("At least one robot should be acting, you can't all WAIT.")
        return out

    def success(self, state: SceneState) -> bool:
        return all(_in_place(state, item) for item in ITEMS)

    def unmet(self, state: SceneState) -> list[str]:
        return [f"{item} is {float(np.linalg.norm(state.objects[item].position - _goal(item))):.2f} m from its "
                f"coaster" + (f", held by {state.holder(item)}" if state.holder(item) is not None else "")
                + f" (in place: let go within {SUCCESS_RADIUS} m)" for item in ITEMS if not _in_place(state, item)]

    def s_base(self, task: TaskSpec) -> int:
        """Pick both handles, open both doors, then one item per round (Chad alone may take them)."""
        return 2 + sum(1 for item in ITEMS if self.region_of(item, task.objects[item].position) == "cabinet")

    def expert_step(self, state: SceneState) -> Step | None:
        if self.success(state):
            return None
        acts = {a.name: Action(WAIT) for a in self.agents}
        for door, agent in DOOR_AGENTS.items():
            if _is_open(state, door):
                continue
            acts[agent] = Action("OPEN", door) if state.held.get(agent) == door else Action("PICK", door)
        if any(a.verb != WAIT for a in acts.values()):
            return Step(acts)
        for item in ITEMS:
            if not _in_place(state, item):
                acts["Chad"] = Action("PICK", item, COASTER_OF[item])
                return Step(acts)
        return None

    def describe(self, state: SceneState) -> str:
        doors = []
        for door in DOORS:
            side = door.split("_")[0]
            h = self._handle(state, door)
            doors.append(f"{side} door is {'open' if _is_open(state, door) else 'closed'}, {door} is at "
                         f"({h[0]:.1f}, {h[1]:.1f}, {h[2]:.1f})")
        lines = ["[Scene description]", ", ".join(doors)]
        cab = state.obstacles.get("cabinet")
        for item in ITEMS:
            o = state.objects[item]
            if _in_place(state, item):
                where = "on its coaster"
            elif cab is not None and float(np.linalg.norm(o.position - cab.position)) < INSIDE:
                where = "inside cabinet"
            else:
                where = f"at ({o.position[0]:.1f}, {o.position[1]:.1f}, {o.position[2]:.1f})"
            lines.append(f"{item} is {where}")
        for a in self.agents:
            p = state.ee[a.name][0]
            lines.append(f"{a.name}'s gripper is at ({p[0]:.1f} {p[1]:.1f} {p[2]:.1f}), holding "
                         f"{state.held.get(a.name) or 'nothing'}")
        return "\n".join(lines)

    def parse_description(self, text: str) -> SceneState:
        """Doors open or closed (at their open angle or 0, hinged where a default cabinet has them), items inside
        a default cabinet, on their coasters or where the text says, grippers' positions and holds."""
        identity = np.array([1.0, 0, 0, 0])
        objects: dict[str, ObjectState] = {}
        held: dict[str, str | None] = {}
        ee: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        cab_pos = np.array([*CABINET_XY, sum(CABINET_Z) / 2])
        for m in DOOR_LINE.finditer(text):
            door = m.group(3)
            if door not in DOORS:
                continue
            angle = OPEN_ANGLE[door] if m.group(2) == "open" else 0.0
            hinge, q = compose(cab_pos, quat_from_yaw(math.pi / 2), np.array([0.34 * SIDE[door], HINGE_Y, 0.0]),
                               quat_from_yaw(angle))
            objects[door] = ObjectState(hinge, q, frozenset(), angle)
        for line in text.splitlines():
            line = line.strip()
            if (m := ITEM_LINE.match(line)) is not None:
                item = m.group(1)
                if m.group(2) == "inside cabinet":
                    dx, dy = ITEM_OFFSET[item]
                    p = cab_pos + np.array([dx, dy, 0.0])
                elif m.group(2) == "on its coaster":
                    x, y = COASTERS[COASTER_OF[item]]
                    p = np.array([x, y, COASTER_TOP + HALF_H[item]])
                else:
                    p = np.array([float(m.group(k)) for k in (3, 4, 5)])
                objects[item] = ObjectState(p, identity, frozenset())
            elif (m := GRIPPER_LINE.match(line)) is not None and m.group(1) in {a.name for a in self.agents}:
                ee[m.group(1)] = (np.array([float(m.group(k)) for k in (2, 3, 4)]), identity)
                held[m.group(1)] = None if m.group(5) == "nothing" else m.group(5)
        missing = [o for o in self.movable if o not in objects] + [a.name for a in self.agents if a.name not in held]
        if missing:
            raise ValueError(f"scene description of {self.name} lacks {', '.join(missing)}")
        return SceneState(objects, held, ee, {"cabinet": ObjectState(cab_pos, quat_from_yaw(math.pi / 2),
                                                                     frozenset())})

    def held_after(self, step: Step, held: dict[str, str]) -> dict[str, str]:
        """A handle stays held through OPEN and WAIT; PICK of a handle holds it; PICK ... PLACE leaves the hand
        empty."""
        out = dict(held)
        for a, act in step.actions.items():
            obj = ALIASES.get(act.obj, act.obj)
            if act.verb == "PICK" and obj in DOORS and not act.target:
                out[a] = obj
            elif act.verb == "PICK" and act.target:
                out.pop(a, None)
        return out
