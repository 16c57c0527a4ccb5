"""Pack Grocery (RoCoBench task_pack; facts section 2): two arms reaching over the same table put six
groceries into the slots of a bin, each move given as an action with a 4-point PATH. High overlap."""

from __future__ import annotations

import math
import re

import mujoco
import numpy as np

from sim.families.common import (
    POINT,
    add_free_object,
    even_path,
    gripper_lines,
    hand_rules,
    read_gripper,
    top_grasp_quats,
)
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase, PromptTexts, Target
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.geometry import quat_from_yaw, yaw_from_quat
from sim.plan import WAIT, Action, Point, Step
from sim.scene import TABLE_TOP_Z
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose, TaskSpec

BIN_CENTRE = (0.45, 0.5, 0.16)
BIN_FLOOR_HALF = (0.35, 0.20, 0.02)
BIN_WALL_TOP = 0.25
BIN_OUTER_HALF = (0.36, 0.21)
SLOTS = {f"bin_{row}_{col}": (BIN_CENTRE[0] + dx, BIN_CENTRE[1] + dy, 0.36)
         for row, dy in (("front", -0.085), ("back", 0.085))
         for col, dx in (("left", -0.2), ("middle", 0.0), ("right", 0.2))}
PLACE_LIFT = {"milk": 0.15, "cereal": 0.12}
GRID = [(x, y) for x in (-0.05, -0.25, -0.50, -0.75) for y in (0.4, 0.6)]
GRID_HALF = (0.05, 0.03)
# Collider half-extents of each item (x, y, z) in its own frame, and its mass [kg] (facts 2.3).
ITEMS = {
    "apple": ((0.04, 0.04, 0.04), 0.444),
    "banana": ((0.09, 0.022, 0.023), 0.111),
    "milk": ((0.035, 0.035, 0.12), 0.513),
    "soda_can": ((0.037, 0.037, 0.06), 0.258),
    "bread": ((0.044, 0.058, 0.042), 0.857),
    "cereal": ((0.06, 0.022, 0.09), 4.752),
}
SYMMETRY = {"apple": 4, "banana": 2, "milk": 4, "soda_can": 4, "bread": 2, "cereal": 2}
GRASP_DEPTH = 0.015  # [m] tcp below an item's top face
TRAVEL_Z = (0.5, 0.75)  # [m] range of the expert's travel height (robots stay below 0.8)
SUCCESS_RADIUS = 0.06
ALICE_SLOTS = ("bin_front_left", "bin_front_middle", "bin_front_right")
BOB_SLOTS = ("bin_back_middle", "bin_back_right", "bin_back_left")  # diagonal to Alice's, round by round
# The stand-in's bin-wall collision: a PATH point inside the wall on the robot's side, 8 cm below the wall
# top (the palm meets the wall even if the fingers straddle it), within the wall's length.
WALL_MISTAKE_Z = 0.17
WALL_MISTAKE_BOX = {agent: ((BIN_CENTRE[0] - 0.2, y, WALL_MISTAKE_Z), (BIN_CENTRE[0] + 0.2, y, WALL_MISTAKE_Z))
                    for agent, y in (("Alice", BIN_CENTRE[1] - BIN_FLOOR_HALF[1]),
                                     ("Bob", BIN_CENTRE[1] + BIN_FLOOR_HALF[1]))}


def _footprint_overlap(p1: tuple, yaw1: float, half1: tuple, p2: tuple, yaw2: float, half2: tuple) -> bool:
    """Separating-axis test of two yawed rectangles on the table, with 1 cm of air between them."""
    def axes(yaw: float) -> list[np.ndarray]:
        return [np.array([math.cos(yaw), math.sin(yaw)]), np.array([-math.sin(yaw), math.cos(yaw)])]

    d = np.array(p2[:2]) - np.array(p1[:2])
    a1, a2 = axes(yaw1), axes(yaw2)
    for axis in a1 + a2:
        r1 = sum(h * abs(float(ax @ axis)) for h, ax in zip(half1[:2], a1, strict=True))
        r2 = sum(h * abs(float(ax @ axis)) for h, ax in zip(half2[:2], a2, strict=True))
        if abs(float(d @ axis)) > r1 + r2 + 0.01:
            return False
    return True




class PackGrocery(Family):
    name = "pack_grocery"
    overlap = "high"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.2, -0.07, 0.15), (-1.3, -0.4, 0.0), (1.6, 1.5, 1.0)),
        AgentSpec("Bob", "panda", (-0.2, 1.05, 0.10), (-1.3, 0.0, 0.0), (1.6, 1.5, 1.0)),
    )
    objects = tuple(ITEMS)
    grammar = Grammar(verbs=("PICK", "PLACE", WAIT), path_verbs=("PICK", "PLACE", WAIT), path_points=4)
    # Calibrated against the paper's "MeCo without S-Planner" row (DeepSeek-V3: 0.24). Under the fair error model
    # (one model for every prompt, poor plans at 0.1) fix rate 0.12 gave plain Central planning 0.233 over 30
    # fresh tasks (0.135: 0.233, 0.16: 0.433, 0.09: 0.033), and plain RoCo, Table 1's planner, 6/30.
    standin = StandinProfile(errors=ErrorModel(0.9, 0.12, 0.1), walls=WALL_MISTAKE_BOX,
                             mistakes=("wall_collision", "robot_collision", "too_high", "missing_line"),
                             poor=("idle_round",))
    evenness_threshold = 0.19
    support_bodies = ("table", "bin")
    # eta: key points every tenth of the reference path keep an S-Planner PATH as even as the validator wants.
    memo = MemoDefaults(k=30, eta=0.1, tau=0.85)
    texts = PromptTexts(
        task_context=(
            "[Task Description]\nTwo robots, Alice and Bob, each hold a gripper. They must put all the groceries "
            "on the table (apple, banana, milk, soda_can, bread, cereal) into the bin, one item per slot. "
            "Alice stands at the front of the table and Bob at the back; both can reach the whole table."),
        action_options=(
            "[Action Options]\n1) PICK <obj> PATH <path>: pick up an item, only when your gripper is empty.\n"
            "2) PLACE <obj> <slot> PATH <path>: put the item you hold into a bin slot (bin_front_left, "
            "bin_front_middle, bin_front_right, bin_back_left, bin_back_middle, bin_back_right).\n"
            "3) WAIT PATH <path>: stay where you are."),
        output_example=(
            "NAME Alice ACTION PICK apple PATH [(0.10, 0.20, 0.50), (0.00, 0.30, 0.50), (-0.10, 0.35, 0.45), "
            "(-0.20, 0.40, 0.35)]\nNAME Bob ACTION PLACE banana bin_back_left PATH [...]"),
        path_instruction=(
            "[How to plan PATH]\nPlan 4 gripper positions from your current gripper position to the target: "
            "smooth and evenly spaced, above every item on the way, clear of the other robot and the bin walls, "
            "below 0.8 and above the table height 0.25. Lift vertically after a PICK before moving to a slot. "
            "If IK failed, choose more reachable points; if a collision is reported, move the path away from "
            "the named bodies; if the path is uneven, make the distances between points equal."),
        path_notes=(
            "Keep every point of a PICK path above the items on the table and come down on the item from about 0.2 "
            "above it; after a PICK, lift vertically before moving to a slot. A WAIT also needs a PATH: repeat your "
            "current gripper position as every point."),
    )

    def build(self, spec: mujoco.MjSpec) -> None:
        box = mujoco.mjtGeom.mjGEOM_BOX
        wood = [0.78, 0.62, 0.42, 1]
        floor = spec.worldbody.add_body(name="bin", pos=list(BIN_CENTRE))
        floor.add_geom(type=box, size=list(BIN_FLOOR_HALF), rgba=wood, friction=[1, 0.005, 0.0001])
        walls = spec.worldbody.add_body(name="bin_walls", pos=list(BIN_CENTRE))
        for pos, size in (([0, -0.2, 0.03], [0.35, 0.01, 0.06]), ([0, 0.2, 0.03], [0.35, 0.01, 0.06]),
                          ([-0.35, 0, 0.03], [0.01, 0.2, 0.06]), ([0.35, 0, 0.03], [0.01, 0.2, 0.06])):
            walls.add_geom(type=box, pos=pos, size=size, rgba=[0.70, 0.55, 0.36, 1])
        for name, pos in SLOTS.items():
            floor.add_site(name=name, pos=[pos[0] - BIN_CENTRE[0], pos[1] - BIN_CENTRE[1], pos[2] - BIN_CENTRE[2]],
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

    def sample(self, seed: int) -> TaskSpec:
        rng = np.random.default_rng(seed)
        cells = rng.choice(len(GRID), size=len(ITEMS), replace=False)
        objects: dict[str, ObjectPose] = {}
        for (name, (half, _)), cell in zip(ITEMS.items(), cells, strict=True):
            cx, cy = GRID[int(cell)]
            for _ in range(30):
                x = float(rng.uniform(cx - GRID_HALF[0], cx + GRID_HALF[0]))
                y = float(rng.uniform(cy - GRID_HALF[1], cy + GRID_HALF[1]))
                yaw = float(rng.uniform(0, 2 * math.pi))
                clear_of_bin = not _footprint_overlap((x, y), yaw, half, BIN_CENTRE, 0.0, BIN_OUTER_HALF)
                if clear_of_bin and not any(_footprint_overlap((x, y), yaw, half, o.position, o.yaw, ITEMS[n][0])
                                            for n, o in objects.items()):
                    break
            objects[name] = ObjectPose((x, y, TABLE_TOP_Z + half[2]), yaw)
        return TaskSpec(self.name, objects, seed=seed)

    def _top(self, state: SceneState, item: str) -> np.ndarray:
        o = state.objects[item]
        return o.position + np.array([0, 0, ITEMS[item][0][2]])

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        top = self._top(state, obj)
        return (float(top[0]), float(top[1]), float(top[2] - GRASP_DEPTH))

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        path = tuple(action.path or ())
        if action.verb == "PICK" and action.obj in ITEMS:
            o = state.objects[action.obj]
            yaw = yaw_from_quat(o.quat)
            target = Target(self.grasp_point(state, agent, action.obj),
                            top_grasp_quats(yaw, SYMMETRY[action.obj], state.ee[agent][1]))
            return [Phase(target, path, grasp=action.obj)]
        if action.verb == "PLACE" and action.target in SLOTS:
            x, y, z = SLOTS[action.target]
            yaw = 0.0 if agent == "Alice" else math.pi / 2
            quats = tuple(tuple(quat_from_yaw(yaw + k * math.pi)) for k in range(2))
            target = Target((x, y, z + PLACE_LIFT.get(action.obj, 0.0)), quats)
            return [Phase(target, path, release=action.obj), Phase(home=True)]
        return []

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        out = []
        lengths = set()
        slots_taken = {self._slot_of(state, i) for i in ITEMS if self._packed(state, i)}
        for agent, act in step.actions.items():
            if act.verb not in ("PICK", "PLACE", WAIT):
                out.append(f"{agent}'s ACTION is invalid, can only PICK or PLACE")
                continue
            if act.verb != WAIT and act.path is None:
                out.append(f"{agent}'s ACTION has no PATH")
            if act.path is not None:
                lengths.add(len(act.path))
            if act.verb == "PLACE":
                if act.target not in SLOTS:
                    out.append(f"{agent}'s ACTION is invalid, target {act.target} not found")
                elif act.target in slots_taken:
                    out.append(f"{agent}'s ACTION is invalid, {act.target} already holds an item")
        if len(lengths) > 1:
            out.append("Planned PATH must have exact same number of steps for all agents")
        out += hand_rules(state, step, self.objects)
        return out

    def _packed(self, state: SceneState, item: str) -> bool:
        o = state.objects[item]
        if state.holder(item) is not None:
            return False
        if o.touching & {"bin", "bin_walls"}:
            return True
        return math.hypot(o.position[0] - BIN_CENTRE[0], o.position[1] - BIN_CENTRE[1]) <= SUCCESS_RADIUS

    def _slot_of(self, state: SceneState, item: str) -> str:
        p = state.objects[item].position
        return min(SLOTS, key=lambda s: (SLOTS[s][0] - p[0]) ** 2 + (SLOTS[s][1] - p[1]) ** 2)

    def success(self, state: SceneState) -> bool:
        return all(self._packed(state, i) for i in ITEMS)

    def unmet(self, state: SceneState) -> list[str]:
        out = []
        for item in (i for i in ITEMS if not self._packed(state, i)):
            p = state.objects[item].position
            out.append(f"{item} is still held by {state.holder(item)}" if state.holder(item) is not None else
                       f"{item} is not in the bin: {math.hypot(p[0] - BIN_CENTRE[0], p[1] - BIN_CENTRE[1]):.2f} m "
                       f"from its centre, touching none of it (packed: in the bin, or within {SUCCESS_RADIUS} m)")
        return out

    def _travel_z(self, state: SceneState, held: str | None) -> float:
        """Carry height: above every other item (packed ones too) by what hangs below the gripper."""
        tops = [self._top(state, i)[2] for i in ITEMS if i != held]
        hang = (2 * ITEMS[held][0][2] - GRASP_DEPTH) if held else 0.03
        return float(np.clip(max(tops + [BIN_WALL_TOP]) + hang + 0.05, *TRAVEL_Z))

    def s_base(self, task: TaskSpec) -> int:
        """Each robot clears its own row with a PICK and a PLACE per item, both at once."""
        front = sum(1 for o in task.objects.values() if o.position[1] < 0.5)
        return 2 * max(front, len(task.objects) - front)

    def expert_step(self, state: SceneState) -> Step | None:
        """Alice clears the front row (y < 0.5) into the front slots, Bob the back row into the back slots,
        both at once: their grippers then stay on their own side of the table. A robot with nothing left
        in its row waits."""
        if self.success(state):
            return None
        holding = {a: state.held.get(a) for a in ("Alice", "Bob")}
        actions: dict[str, Action] = {}
        if any(holding.values()):
            taken = {self._slot_of(state, i) for i in ITEMS if self._packed(state, i)}
            for a, item in holding.items():
                own, other = (ALICE_SLOTS, BOB_SLOTS) if a == "Alice" else (BOB_SLOTS, ALICE_SLOTS)
                free = [s for s in own + other if s not in taken]
                if not item or not free:
                    continue
                taken.add(free[0])
                x, y, z = SLOTS[free[0]]
                goal = (x, y, z + PLACE_LIFT.get(item, 0.0))
                path = even_path(tuple(state.ee[a][0]), goal, self._travel_z(state, item))
                actions[a] = Action("PLACE", item, free[0], path)
        else:
            todo = sorted((i for i in ITEMS if not self._packed(state, i)), key=lambda i: -state.objects[i].position[0])
            for a, in_row in (("Alice", lambda y: y < 0.5), ("Bob", lambda y: y >= 0.5)):
                mine = [i for i in todo if in_row(state.objects[i].position[1])]
                if not mine:
                    continue
                goal = self.grasp_point(state, a, mine[0])
                actions[a] = Action("PICK", mine[0], path=even_path(tuple(state.ee[a][0]), goal,
                                                                    self._travel_z(state, None)))
        if not actions:
            return None
        for a in ("Alice", "Bob"):
            actions.setdefault(a, self.idle_action(state, a))
        return Step({a: actions[a] for a in ("Alice", "Bob")})

    def describe(self, state: SceneState) -> str:
        lines = ["[Scene description]",
                 "The robots must stay below height 0.8 and above the table height 0.25."]
        for item in ITEMS:
            top = self._top(state, item) + np.array([0, 0, 0.05])
            where = f"inside slot {self._slot_of(state, item)}" if self._packed(state, item) else "on table"
            lines.append(f"{item}: ({top[0]:.2f}, {top[1]:.2f}, {top[2]:.2f}), {where}")
        for slot, (x, y, z) in SLOTS.items():
            lines.append(f"{slot}: ({x:.2f}, {y:.2f}, {z:.2f})")
        lines += gripper_lines(state, tuple(a.name for a in self.agents))
        return "\n".join(lines)

    def parse_description(self, text: str) -> SceneState:
        """Items back from their top coordinates (packed ones touch the bin), grippers' positions and holds;
        orientations are not in the text and come back as identity."""
        item_re = re.compile(rf"^(\w+): {POINT}, (on table|inside slot \w+)$")
        identity = np.array([1.0, 0, 0, 0])
        names = tuple(a.name for a in self.agents)
        objects, held, ee = {}, {}, {}
        for line in text.splitlines():
            m = item_re.match(line.strip())
            if m and m.group(1) in ITEMS:
                name = m.group(1)
                top = np.array([float(m.group(k)) for k in (2, 3, 4)]) - np.array([0, 0, 0.05])
                touching = frozenset({"bin"} if m.group(5).startswith("inside") else {"table"})
                objects[name] = ObjectState(top - np.array([0, 0, ITEMS[name][0][2]]), identity, touching)
            read_gripper(line, names, ee, held)
        missing = [i for i in ITEMS if i not in objects] + [a.name for a in self.agents if a.name not in ee]
        if missing:
            raise ValueError(f"scene description of {self.name} lacks {', '.join(missing)}")
        return SceneState(objects, held, ee)
