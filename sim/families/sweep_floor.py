"""Sweep Floor (RoCoBench task_sweep; facts section 6): Alice holds a dustpan and Bob a broom, both welded from
t = 0; Bob sweeps three cubes one by one into the dustpan Alice holds in front of each, and Alice dumps them into
a trash bin. Low overlap with one region (paper, appendix: the table cannot be partitioned).

Model choices the facts do not make, each measured (sim check seeds 0-29: 30 of 30):
- The tools are `Welded` bodies: welded to the tcp at reset, ghosted from the robots, carried in planning; what
  each may push or carry is `Family.tool_contacts` (facts 6.5). Their welds' solref is (0.005, 1): the dustpan
  sags 0.3 mm at home (MuJoCo's default 0.02 s: 2.5 mm and 0.6 degrees, which sets it into the table at MOVE).
- The dustpan is held by its handle, the gripper pointing down; its floor hovers 1 mm over the table at MOVE and
  ends at the mouth in a wedge (7.6 degrees, friction 0.5) that a pushed cube climbs.
- The broom is held upright 0.30 above its bottom (the facts: 0.43, which puts the dustpan's rim beyond the
  Panda's reach); it sweeps 15 mm above the table, pushing a cube below its centre, so the cube slides and never
  tips. MOVE hovers it 0.11 above the table, 8 cm behind the cube (clear of a turned cube's corner); SWEEP sets it
  down there, pushes to the rim, goes back along the push and up (the facts: MOVE sets it down 0.3 behind).
- The expert sweeps the cube nearest to Alice first, so the dustpan never comes down on a cube still on the table.
- DUMP carries the dustpan to the bin's right with its mouth turned toward -x and tips it by 65 degrees about its
  rim, held at (-0.42, 0.5, 0.31); the facts' tipping (mouth toward +y, in front of Alice) is out of the UR5e's
  reach with this grip. The dustpan's floor friction is 1 (the facts: 2, which holds a cube up to 63 degrees):
  cubes still ride along at the UR5e's accelerations.
- The bin's flared walls are static geoms at the middle of the facts' near-locked hinge ranges (0.605 and 0.485
  rad); RoCo's hinges move by at most 0.01 rad.
- Deliberate departure: the scene text gives cube positions with 2 decimals (the facts: 1), so the stand-in can
  tell from it whether the tools are at a cube.
"""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np

from sim.families.bodies import Welded
from sim.families.common import POINT, add_free_object
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase, PromptTexts, Target
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.geometry import quat_mul
from sim.plan import WAIT, Action, Point, Step
from sim.scene import TABLE_TOP_Z
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose, TaskSpec

CUBES = ("red_cube", "green_cube", "blue_cube")
CUBE_HALF = 0.025
CUBE_RGBA = {"red_cube": (0.839, 0.373, 0.373, 1), "green_cube": (0.008, 0.62, 0.451, 1),
             "blue_cube": (0.003, 0.451, 0.698, 1)}
PANELS_X = (0.30, 0.55, 0.80, 1.05)  # sampling rectangles panel2..panel5 at y 0.5 (facts 6.3)
PANEL_Y, PANEL_HALF = 0.5, (0.08, 0.10)
BIN = (-0.5, 0.5)  # trash bin centre (facts 6.3)
BIN_BOTTOM = (-0.5, 0.5, 0.13)  # the success rule's reference point: the bin floor box's centre
BIN_FLOOR_HALF = (0.12, 0.18, 0.04)
SUCCESS_RADIUS = 0.2
# Dustpan, in its own frame: x toward the mouth, origin at the floor's top centre.
PAN_FLOOR_HALF = (0.115, 0.115, 0.003)
PAN_WALL_H = 0.025  # [m] the walls' half height
PAN_WEDGE = 0.045  # [m] length of the mouth's wedge, from the floor's top edge down to its underside
PAN_GRASP = (-0.16, 0.0, 0.05)  # the handle point held in Alice's tcp
PAN_RIM = (PAN_FLOOR_HALF[0], 0.0, 0.0)  # the tool's reference site: the floor's front edge
PAN_HOVER = 0.001  # [m] the floor's underside above the table at MOVE
WELD_SOLREF = (0.005, 1.0)  # the tools' welds: 0.3 mm sag of the dustpan at home (MuJoCo's default 0.02: 2.5 mm)
# Broom, in its own frame: origin at the grasp (Bob's tcp), z up, head across y.
BROOM_BOTTOM = 0.30  # below the grasp (facts: 0.43 below the handle, which puts the rim beyond the Panda's reach)
BROOM_HEAD_HALF = (0.032, 0.07, 0.08)
SWEEP_CLEARANCE = 0.015  # [m] the broom's bottom above the table while sweeping
HOVER_CLEARANCE = 0.11  # [m] ... and while hovering (MOVE)
BEHIND = 0.08  # [m] where SWEEP sets the broom down behind a cube: its head clears a turned cube's corner
PAN_AHEAD = 0.06  # [m] the wedge's tip this far in front of the cube's centre at MOVE
DUMP_RIM = (-0.42, 0.5, 0.31)  # where the rim is held while the dustpan tips, its mouth toward -x
DUMP_TILT = math.radians(65)
LIFT_Z = 0.45  # [m] Alice's tcp height carrying the dustpan to the bin
ALICE_QUAT = (0.0, 0.0, 0.0, 1.0)  # Alice's home orientation: pointing down, fingers along x
BOB_QUAT = (1.0, 0.0, 0.0, 0.0)  # Bob's home orientation: pointing down
READY_TOL = 0.03  # [m] a tcp this near its MOVE pose for a cube is at that cube
IN_FRONT_DZ = 0.1  # facts 6.7: cubes within this height of a tool's reference site are "in front of" it
PAN_FRICTION = 1.0  # the dustpan floor's (facts: 2, which holds a cube up to 63 degrees of tilt)
STEP_LEN = 0.04  # [m] spacing of the waypoints of a straight push or tilt


def _yaw_quat(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


PAN_IN_TCP = _yaw_quat(-math.pi / 2)  # the mouth (local x) along the tcp's -y: world +y at Alice's home
BROOM_IN_TCP = _yaw_quat(math.pi / 2)  # the head's width (local y) along world x at Bob's home


def _tool_offset(local: Point, quat_tcp: tuple[float, ...], grasp: Point) -> np.ndarray:
    """A point of a tool (its own frame) in the tcp frame, the tool held at its point `grasp`."""
    return _rot(quat_tcp, tuple(np.subtract(local, grasp)))


def _rot(quat: tuple[float, ...] | np.ndarray, v: Point) -> np.ndarray:
    q = np.array(quat, float)
    p = quat_mul(quat_mul(q, np.array([0.0, *v])), q * np.array([1, -1, -1, -1]))
    return p[1:]


PAN_ORIGIN_TCP = _tool_offset((0.0, 0.0, 0.0), PAN_IN_TCP, PAN_GRASP)
PAN_RIM_TCP = _tool_offset(PAN_RIM, PAN_IN_TCP, PAN_GRASP)
BROOM_BOTTOM_TCP = np.array([0.0, 0.0, -BROOM_BOTTOM])
ALICE_MOVE_Z = TABLE_TOP_Z + PAN_HOVER + 2 * PAN_FLOOR_HALF[2] - PAN_ORIGIN_TCP[2]
SWEEP_Z = TABLE_TOP_Z + SWEEP_CLEARANCE + BROOM_BOTTOM
HOVER_Z = TABLE_TOP_Z + HOVER_CLEARANCE + BROOM_BOTTOM
CUBE_LINE = re.compile(rf"^(\w+_cube) is at {POINT}, (inside dustpan|inside trash_bin|on the table);$")
GRIPPER_LINE = re.compile(rf"^(Alice|Bob)'s gripper is at {POINT}, holding (dustpan|broom)")


def _world(p_ee: np.ndarray, quat: tuple[float, ...], p_tcp: np.ndarray) -> np.ndarray:
    return np.asarray(p_ee, float) + _rot(quat, tuple(p_tcp))


def _tilted(theta: float) -> tuple[float, float, float, float]:
    """Alice's orientation at the bin: the dustpan's mouth turned to face -x (the bin, from its right), then
    down by `theta` about world y."""
    yaw = np.array(_yaw_quat(math.pi / 2))
    tilt = np.array([math.cos(-theta / 2), 0.0, math.sin(-theta / 2), 0.0])
    return tuple(float(v) for v in quat_mul(tilt, quat_mul(yaw, np.array(ALICE_QUAT))))


def _pt(p: np.ndarray | tuple) -> Point:
    return tuple(round(float(v), 4) for v in p)


class SweepFloor(Family):
    name = "sweep_floor"
    overlap = "low"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.2, -0.2, 0.15), (-1.3, -0.4, 0.0), (1.6, 1.5, 1.0)),
        AgentSpec("Bob", "panda", (0.6, 1.02, 0.10), (-1.3, 0.0, 0.0), (1.6, 1.5, 1.0)),
    )
    objects = CUBES
    bodies = (Welded("dustpan", "Alice", _pt(PAN_ORIGIN_TCP), PAN_IN_TCP, WELD_SOLREF),
              Welded("broom", "Bob", (0.0, 0.0, 0.0), BROOM_IN_TCP, WELD_SOLREF))
    grammar = Grammar(verbs=("MOVE", "SWEEP", "DUMP", WAIT), compound=None)
    # Calibrated with RoCo (Table 1's planner) against Table 1's "w/o S-Planner" row on Sweep Floor (DeepSeek-V3:
    # 0.52), idle rounds at 0.1: fix rate 0.28 gave plain RoCo 22/30, 0.23 16/30, 0.18 6/30. An LLM
    # here gives the round's one action to both robots (Alice SWEEPs with Bob, Bob DUMPs with Alice) or leaves a
    # robot out.
    standin = StandinProfile(errors=ErrorModel(0.9, 0.23, 0.1), mistakes=("copied_action", "missing_line"),
                             poor=("idle_round",))
    support_bodies = ("table", "trash_bin")
    memo = MemoDefaults(k=9, eps=0.05)
    texts = PromptTexts(
        task_context=(
            "[Task Description]\nTwo robots, Alice and Bob, must sweep every cube on the table into the "
            "trash_bin. Alice holds a dustpan and Bob holds a broom. Alice moves the dustpan in front of a cube, "
            "Bob sweeps the cube into the dustpan while Alice waits, and once the cubes are in the dustpan Alice "
            "dumps them into the trash_bin."),
        action_options=(
            "[Action Options]\n1) MOVE <cube>: move your tool next to a cube: Alice puts the dustpan in front of "
            "it, Bob puts the broom behind it. Both robots should MOVE to the same cube.\n"
            "2) SWEEP <cube>: only Bob, only when both tools are at the cube: sweep it into the dustpan. Alice "
            "must WAIT while Bob SWEEPs.\n3) DUMP: only Alice, when the dustpan holds cubes: dump them into the "
            "trash_bin.\n4) WAIT: do nothing this round."),
        output_example=(
            "NAME Alice ACTION MOVE yellow_cube\nNAME Bob ACTION MOVE yellow_cube"),
        agent_goals={"Alice": "hold the dustpan in front of each cube, then dump the cubes into the trash_bin",
                     "Bob": "sweep each cube into the dustpan"},
        agent_note="Alice must WAIT while Bob SWEEPs.",
    )
    # The broom pushes cubes and the dustpan carries them (facts 6.5's allowed contacts).
    tool_contacts = {"broom": CUBES, "dustpan": CUBES}

    def build(self, spec: mujoco.MjSpec) -> None:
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
            centre = pivot + _rot(tuple(quat), (0.0, 0.0, 0.05))
            wall = trash.add_body(pos=list(centre), quat=list(quat))
            wall.add_geom(type=box, size=list(half), rgba=grey, **solid)
        for name in CUBES:
            add_free_object(spec, name, [-1.2, -0.6 + 0.1 * CUBES.index(name), 1.0],
                            [dict(type=box, size=[CUBE_HALF] * 3, density=1000, rgba=list(CUBE_RGBA[name]),
                                  **solid)])
        self._build_dustpan(spec, box, mesh, solid)
        broom = spec.worldbody.add_body(name="broom", pos=[0.9, -0.6, 1.0])
        broom.add_freejoint(name="broom")
        wood = [0.76, 0.6, 0.42, 1]
        broom.add_geom(type=box, size=[0.013, 0.013, 0.2], pos=[0, 0, 0.1 - 0.2], density=800, rgba=wood,
                       friction=[0.95, 0.6, 0.1], **solid)
        broom.add_geom(type=box, size=list(BROOM_HEAD_HALF), pos=[0, 0, -BROOM_BOTTOM + BROOM_HEAD_HALF[2]],
                       density=800, rgba=[0.55, 0.4, 0.25, 1], friction=[0.95, 0.6, 0.1], **solid)

    def _build_dustpan(self, spec: mujoco.MjSpec, box: int, mesh: int, solid: dict) -> None:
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

    def sample(self, seed: int) -> TaskSpec:
        """Facts 6.4: three of the four rectangles without replacement, then per cube x, y and yaw."""
        rng = np.random.default_rng(seed)
        panels = rng.choice(len(PANELS_X), size=len(CUBES), replace=False)
        objects = {}
        for cube, k in zip(CUBES, panels, strict=True):
            x = float(rng.uniform(PANELS_X[k] - PANEL_HALF[0], PANELS_X[k] + PANEL_HALF[0]))
            y = float(rng.uniform(PANEL_Y - PANEL_HALF[1], PANEL_Y + PANEL_HALF[1]))
            yaw = float(rng.uniform(0, 2 * math.pi))
            objects[cube] = ObjectPose((x, y, TABLE_TOP_Z + CUBE_HALF), yaw)
        return TaskSpec(self.name, objects, seed=seed)

    def region_of(self, obj: str, position: Point) -> str:
        """One region, the table (paper, appendix); a cube submitted inside the bin lies outside it."""
        return "trash_bin" if _in_bin(position) else "table"

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        """Only the tools are ever held, welded at reset where the tcp is."""
        return _pt(state.ee[agent][0])

    # -- where things are ---------------------------------------------------------------------------------

    def where(self, state: SceneState, cube: str) -> str:
        """"dustpan", "trash_bin", "table", or "lost" (fallen off the table)."""
        o = state.objects[cube]
        if _in_bin(o.position) or "trash_bin" in o.touching:
            return "trash_bin"
        if "dustpan" in o.touching and "table" not in o.touching:
            return "dustpan"
        return "table" if o.position[2] > TABLE_TOP_Z else "lost"

    def move_target(self, state: SceneState, agent: str, cube: str) -> Point:
        """The tcp position of a MOVE to `cube`: Alice's dustpan wedge PAN_AHEAD in front of it, Bob's broom
        hovering BEHIND it."""
        x, y, _ = state.objects[cube].position
        if agent == "Alice":
            tip = _rot(ALICE_QUAT, tuple(PAN_RIM_TCP))[1] + PAN_WEDGE
            return _pt((x, y - PAN_AHEAD - tip, ALICE_MOVE_Z))
        return _pt((x, y + BEHIND, HOVER_Z))

    def at_cube(self, state: SceneState, agent: str, cube: str) -> bool:
        return math.dist(state.ee[agent][0], self.move_target(state, agent, cube)) < READY_TOL

    def tool_site(self, state: SceneState, agent: str) -> np.ndarray:
        """The tool's reference site (facts 6.7: dustpan_rim, broom_bottom), its tool as at the home
        orientation."""
        if agent == "Alice":
            return _world(state.ee[agent][0], ALICE_QUAT, PAN_RIM_TCP)
        return _world(state.ee[agent][0], BOB_QUAT, BROOM_BOTTOM_TCP)

    # -- actions ------------------------------------------------------------------------------------------

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        cur = np.array(state.ee[agent][0])
        if action.verb == "MOVE" and action.obj in CUBES:
            goal = self.move_target(state, agent, action.obj)
            quat = ALICE_QUAT if agent == "Alice" else BOB_QUAT
            travel = max(cur[2], goal[2]) + (0.02 if agent == "Alice" else 0.0)
            if agent == "Alice" and cur[2] > ALICE_MOVE_Z + 0.05:
                travel = max(cur[2] - 0.1, ALICE_MOVE_Z + 0.09)
            wps = (_pt((cur[0], cur[1], travel)), _pt((goal[0], goal[1], travel)))
            return [Phase(Target(goal, (quat,)), wps)]
        if action.verb == "SWEEP" and action.obj in CUBES and agent == "Bob":
            x, y, _ = state.objects[action.obj].position
            rim = state_rim(state)
            down = _pt((x, y + BEHIND, SWEEP_Z))
            end = _pt((rim[0], rim[1], SWEEP_Z))
            back = _pt((x, y + BEHIND, HOVER_Z))
            q = (BOB_QUAT,)
            return [Phase(Target(down, q)), Phase(Target(end, q), _line(down, end)),
                    Phase(Target(back, q), (*_line(end, down), down))]
        if action.verb == "DUMP" and agent == "Alice":
            rim = np.array(DUMP_RIM)
            level = _pt(rim - _rot(_tilted(0.0), tuple(PAN_RIM_TCP)))
            lift = (_pt((cur[0], cur[1], LIFT_Z)), _pt((level[0], level[1], LIFT_Z)))
            steps = max(2, int(math.ceil(DUMP_TILT / math.radians(15))))
            tilts = [DUMP_TILT * k / steps for k in range(1, steps)]
            tipping = tuple(_pt(rim - _rot(_tilted(t), tuple(PAN_RIM_TCP))) for t in tilts)
            tipped = _pt(rim - _rot(_tilted(DUMP_TILT), tuple(PAN_RIM_TCP)))
            return [Phase(Target(level, (_tilted(0.0),)), lift),
                    Phase(Target(tipped, (_tilted(DUMP_TILT),)), tipping), Phase(home=True)]
        return []

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        """Facts 6.5's task checks, and who may SWEEP and DUMP (the tool's holder)."""
        out = []
        acts = step.actions
        for agent, act in acts.items():
            if act.verb == "MOVE" and (not act.obj or "cube" not in act.obj):
                out.append("MOVE target must be a cube, you can directly dump without moving to trash_bin")
            elif act.verb in ("MOVE", "SWEEP") and act.obj not in CUBES:
                out.append(f"{agent}'s ACTION is invalid, {act.obj} does not exist in the environment")
            elif act.verb == "SWEEP" and state.held.get(agent) != "broom":
                out.append(f"{agent} can't SWEEP, only the robot holding the broom can SWEEP")
            elif act.verb == "SWEEP" and self.where(state, act.obj) != "table":
                out.append(f"{agent} can't SWEEP {act.obj}, it is not on the table")
            elif act.verb == "DUMP" and state.held.get(agent) != "dustpan":
                out.append(f"{agent} can't DUMP, only the robot holding the dustpan can DUMP")
        sweepers = [a for a, act in acts.items() if act.verb == "SWEEP" and state.held.get(a) == "broom"]
        for sweeper in sweepers:
            for other, act in acts.items():
                if other != sweeper and act.verb != WAIT:
                    out.append(f"{other} must WAIT while {sweeper} SWEEPs")
        if any(act.verb == "DUMP" for act in acts.values()):
            out += [f"Bad action for {a}, it can only MOVE or WAIT" for a, act in acts.items()
                    if act.verb not in ("DUMP", "MOVE", WAIT)]
        return out

    def success(self, state: SceneState) -> bool:
        """Facts 6.6: every cube within 0.2 m (3-D) of the bin floor's centre."""
        return all(math.dist(state.objects[c].position, BIN_BOTTOM) <= SUCCESS_RADIUS for c in CUBES)

    def unmet(self, state: SceneState) -> list[str]:
        return [f"{c} is {d:.2f} m from the bin floor's centre (at most {SUCCESS_RADIUS} m)" for c in CUBES
                if (d := math.dist(state.objects[c].position, BIN_BOTTOM)) > SUCCESS_RADIUS]

    def s_base(self, task: TaskSpec) -> int:
        """MOVE and SWEEP per cube on the table, then one DUMP."""
        n = sum(not _in_bin(p.position) for p in task.objects.values())
        return 2 * n + 1 if n else 0

    def expert_step(self, state: SceneState) -> Step | None:
        """Cubes nearest to Alice first (the dustpan then never comes down on a cube): both MOVE to it, then Bob
        SWEEPs it while Alice WAITs; once none is left on the table, Alice DUMPs while Bob WAITs."""
        if self.success(state):
            return None
        where = {c: self.where(state, c) for c in CUBES}
        if "lost" in where.values():
            return None
        # By y as the scene text gives it, so the stand-in reading the text picks the same cube.
        table = sorted((c for c in CUBES if where[c] == "table"),
                       key=lambda c: (float(f"{state.objects[c].position[1]:.2f}"), CUBES.index(c)))
        if not table:
            return Step({"Alice": Action("DUMP"), "Bob": Action(WAIT)})
        cube = table[0]
        if self.at_cube(state, "Alice", cube) and self.at_cube(state, "Bob", cube):
            return Step({"Alice": Action(WAIT), "Bob": Action("SWEEP", cube)})
        return Step({"Alice": Action("MOVE", cube), "Bob": Action("MOVE", cube)})

    def held_after(self, step: Step, held: dict[str, str]) -> dict[str, str]:
        """The tools stay welded whatever the robots do."""
        return dict(held)

    # -- scene text ---------------------------------------------------------------------------------------

    def describe(self, state: SceneState) -> str:
        lines = ["[Scene description]"]
        where = {c: self.where(state, c) for c in CUBES}
        for c in CUBES:
            p = state.objects[c].position
            text = {"dustpan": "inside dustpan", "trash_bin": "inside trash_bin"}.get(where[c], "on the table")
            lines.append(f"{c} is at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}), {text};")
        for a in self.agents:
            p = state.ee[a.name][0]
            line = f"{a.name}'s gripper is at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}), holding {state.held.get(a.name)}"
            site = self.tool_site(state, a.name)
            for c in CUBES:
                q = state.objects[c].position
                if where[c] == "table" and abs(q[2] - site[2]) < IN_FRONT_DZ:
                    line += f", in front of {c} with distance: {math.dist(site[:2], q[:2]):.2f}"
            lines.append(line)
        return "\n".join(lines)

    def parse_description(self, text: str) -> SceneState:
        """Cubes, grippers and tools back from the text; a cube touches what the text says it is in, the tools
        are where the grippers hold them at the home orientation."""
        identity = np.array([1.0, 0, 0, 0])
        objects, held, ee = {}, {}, {}
        for line in text.splitlines():
            line = line.strip()
            m = CUBE_LINE.match(line)
            if m and m.group(1) in CUBES:
                touching = {"inside dustpan": "dustpan", "inside trash_bin": "trash_bin"}.get(m.group(5), "table")
                objects[m.group(1)] = ObjectState(np.array([float(m.group(k)) for k in (2, 3, 4)]), identity,
                                                  frozenset({touching}))
                continue
            m = GRIPPER_LINE.match(line)
            if m:
                quat = np.array(ALICE_QUAT if m.group(1) == "Alice" else BOB_QUAT)
                ee[m.group(1)] = (np.array([float(m.group(k)) for k in (2, 3, 4)]), quat)
                held[m.group(1)] = m.group(5)
        missing = [c for c in CUBES if c not in objects] + [a.name for a in self.agents if a.name not in ee]
        if missing:
            raise ValueError(f"scene description of {self.name} lacks {', '.join(missing)}")
        for tool, agent, p_tcp in (("dustpan", "Alice", PAN_ORIGIN_TCP), ("broom", "Bob", np.zeros(3))):
            objects[tool] = ObjectState(_world(ee[agent][0], tuple(ee[agent][1]), p_tcp), identity,
                                        frozenset({agent}))
        return SceneState(objects, held, ee)


def state_rim(state: SceneState) -> np.ndarray:
    """The dustpan's rim (its floor's front edge) in the world, from the dustpan's pose."""
    o = state.objects["dustpan"]
    return o.position + _rot(tuple(o.quat), PAN_RIM)


def _line(a: Point, b: Point) -> tuple[Point, ...]:
    """Points every STEP_LEN strictly between a and b: a push stays on its straight line."""
    n = max(1, int(math.dist(a, b) / STEP_LEN))
    return tuple(_pt(np.array(a) + (np.array(b) - np.array(a)) * k / n) for k in range(1, n))


def _in_bin(p: Point | np.ndarray) -> bool:
    return math.dist(tuple(float(v) for v in p), BIN_BOTTOM) <= SUCCESS_RADIUS
