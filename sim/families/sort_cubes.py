"""Sort Cubes (RoCoBench task_sort; facts section 5): three arms with disjoint reach along a 7-panel line sort
three cubes onto their own coloured plates, handing over through the shared panels 3 and 5. Low overlap.

The scenes are MeCoBench's (paper, appendix "Sort Cubes"): the three plates divide the table into four regions
(around panels 1, 3, 5 and 7); each cube lies in one of them, one cube to a region, at a random position and yaw
inside it, and Pi compares seven regions (the four and the three plates). RoCoBench's own layout (each cube at
the centre of a panel of its far list, facts 5.4) is the sampler variant `rocobench`."""

from __future__ import annotations

import heapq
import itertools
import math

import mujoco
import numpy as np

from sim.families.common import add_free_object, hand_rules, top_grasp_quats
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase, PromptTexts, Target
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.geometry import yaw_from_quat
from sim.plan import WAIT, Action, Point, Step
from sim.scene import TABLE_TOP_Z
from sim.state import ObjectState, SceneState
from sim.task import ObjectPose, TaskSpec

LINE_Y = 0.5
PANEL_X = {"panel1": -1.12, "panel2": -0.8, "panel3": -0.4, "panel4": 0.0, "panel5": 0.4, "panel6": 0.8,
           "panel7": 1.2}
PANELS = tuple(PANEL_X)
PLATE_HALF = (0.14, 0.14, 0.02)
PLATE_TOP_Z = 0.18
PLATE_COLOUR = {"panel2": (0.003, 0.451, 0.698, 1), "panel4": (0.984, 0.686, 0.894, 1),
                "panel6": (0.8, 0.7, 0.0, 1)}
GOAL = {"blue_square": "panel2", "pink_polygon": "panel4", "yellow_trapezoid": "panel6"}
TARGET_PANELS = frozenset(GOAL.values())
PLATES = tuple(sorted(TARGET_PANELS, key=PANEL_X.get))  # left to right
# The far lists of facts 5.4: every cube starts away from its own plate.
FAR = {"blue_square": ("panel5", "panel7", "panel6"), "pink_polygon": ("panel1", "panel7", "panel2"),
       "yellow_trapezoid": ("panel1", "panel3", "panel2")}
CUBE_HEIGHT = {"blue_square": 0.08, "pink_polygon": 0.105, "yellow_trapezoid": 0.07}
SYMMETRY = {"blue_square": 4, "pink_polygon": 4, "yellow_trapezoid": 2}
REACH = {"Alice": ("panel1", "panel2", "panel3"), "Bob": ("panel3", "panel4", "panel5"),
         "Chad": ("panel5", "panel6", "panel7")}
# Shared panels: per-robot offsets so two robots never meet on one (facts 5.5).
SHARED_OFFSET = {("panel3", "Bob"): (-0.12, -0.1), ("panel3", None): (0.12, 0.1),
                 ("panel5", "Bob"): (0.12, -0.1), ("panel5", None): (-0.12, 0.1)}
GRASP_DEPTH = {"ur5e_gripper": 0.015, "panda": 0.015, "ur5e_suction": 0.0}  # tcp below the top face [m]
DROP_CLEARANCE = 0.03  # [m] a placed cube is released this far above its support
SUCCESS_RADIUS = 0.1
# MeCoBench's four regions between and beside the plates, named by the panel at their centre: where a cube's
# origin may be drawn [m] (the plates' edges at +-0.14 from their centres, a cube's half width and 2 cm kept clear;
# panel 1's and 7's outer edges inside Alice's and Chad's reach).
REGION_X = {"panel1": (-1.30, -1.02), "panel3": (-0.58, -0.22), "panel5": (0.22, 0.58), "panel7": (1.02, 1.32)}
REGION_Y = (0.40, 0.60)


def _support_top(panel: str) -> float:
    return PLATE_TOP_Z if panel in TARGET_PANELS else TABLE_TOP_Z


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


class SortCubes(Family):
    name = "sort_cubes"
    overlap = "low"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.7, 1.05, 0.10), (-1.4, 0.1, 0.16), (-0.1, 1.3, 1.0)),
        AgentSpec("Bob", "panda", (0.0, -0.05, 0.10), (-0.7, -0.21, 0.16), (0.7, 1.3, 1.0)),
        AgentSpec("Chad", "ur5e_suction", (0.9, 1.05, 0.10), (0.2, 0.1, 0.16), (1.5, 1.3, 1.0)),
    )
    objects = ("blue_square", "pink_polygon", "yellow_trapezoid")
    grammar = Grammar(verbs=("PICK", "PLACE", WAIT))
    # Calibrated with RoCo (Table 1's planner) on MeCoBench's scenes against Table 1's "w/o S-Planner" row
    # (DeepSeek-V3: 0.51), poor plans (reachable detours) at 0.1 of right answers. Fix rate 0.14: without silent
    # mistakes plain RoCo succeeded 19/30, with a fifth of the wrong answers silent (a cube misplaced) 15/30, but
    # 11 of the 15 took more steps than S_base (a warm-up of 30 tries cached one task); fix rate 0.12 with silent
    # 0.05: 17/30, 6 of them over S_base.
    standin = StandinProfile(
        errors=ErrorModel(0.9, 0.12, 0.1, 0.05), mistakes=("wrong_target", "unreachable_pick", "missing_line"),
        wrong_targets={cube: tuple(sorted(p for c, p in GOAL.items() if c != cube)) for cube in GOAL},
        poor=("detour",), detours=dict.fromkeys(GOAL, ("panel3", "panel5")),
        silent=("misplaced",), misplacements=dict.fromkeys(GOAL, tuple(REGION_X)))
    support_bodies = ("table", "panel2", "panel4", "panel6")
    memo = MemoDefaults(k=50, eps=0.05)
    texts = PromptTexts(
        task_context=(
            "[Task Description]\nThree robots, Alice, Bob and Chad, stand along a line of 7 panels on a table, "
            "panel1 to panel7 from left to right. Cubes must be sorted onto their own coloured panels: "
            "Alice must put blue_square on panel2, Bob must put pink_polygon on panel4, Chad must put "
            "yellow_trapezoid on panel6. Alice can reach panel1, panel2, panel3; Bob can reach panel3, panel4, "
            "panel5; Chad can reach panel5, panel6, panel7. Hand cubes over on the shared panels."),
        action_options=(
            "[Action Options]\n1) PICK <cube> PLACE <panel>: pick a cube from a panel you can reach and place it "
            "on a panel you can reach. A cube can only be placed on its own target panel, panel1, panel3, panel5 "
            "or panel7.\n2) WAIT: do nothing this round."),
        output_example=(
            "NAME Alice ACTION PICK red_square PLACE panel3\nNAME Bob ACTION WAIT\n"
            "NAME Chad ACTION PICK green_trapezoid PLACE panel6"),
        agent_goals={"Alice": "put blue_square on panel2", "Bob": "put pink_polygon on panel4",
                     "Chad": "put yellow_trapezoid on panel6"},
        agent_note="At least one robot must act in every round; you can't all WAIT.",
    )

    def build(self, spec: mujoco.MjSpec) -> None:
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

    def sample(self, seed: int) -> TaskSpec:
        """MeCoBench: the cubes in three of the four regions, each at a random position and yaw inside its own."""
        rng = np.random.default_rng(seed)
        regions = [str(r) for r in rng.permutation(list(REGION_X))[:len(self.objects)]]
        objects = {}
        for cube, region in zip(self.objects, regions, strict=True):
            x, y = rng.uniform(*REGION_X[region]), rng.uniform(*REGION_Y)
            yaw = float(rng.uniform(0, 2 * math.pi))
            objects[cube] = ObjectPose((float(x), float(y), TABLE_TOP_Z + CUBE_HEIGHT[cube] / 2), yaw)
        return TaskSpec(self.name, objects, seed=seed)

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench: each cube at the centre of a free panel of its far list (facts 5.4), at a random yaw."""
        rng = np.random.default_rng(seed)
        free = set(PANELS)
        objects = {}
        for cube in self.objects:
            options = [p for p in FAR[cube] if p in free]
            panel = options[int(rng.integers(len(options)))]
            free.discard(panel)
            yaw = float(rng.uniform(0, 2 * math.pi))
            z = _support_top(panel) + CUBE_HEIGHT[cube] / 2
            objects[cube] = ObjectPose((PANEL_X[panel], LINE_Y, z), yaw)
        return TaskSpec(self.name, objects, seed=seed)

    def region_of(self, obj: str, position: Point) -> str:
        """Pi's seven regions: a plate (its top, widened by a cube's half width), else the region between or
        beside the plates it falls in along the line, named by that region's panel."""
        x, y = float(position[0]), float(position[1])
        for plate in PLATES:
            if abs(x - PANEL_X[plate]) <= PLATE_HALF[0] + 0.04 and abs(y - LINE_Y) <= PLATE_HALF[1] + 0.04:
                return plate
        return next((region for region, plate in zip(REGION_X, PLATES, strict=False) if x < PANEL_X[plate]),
                    "panel7")

    def _panel_of(self, state: SceneState, cube: str) -> str:
        o = state.objects[cube]
        for p in TARGET_PANELS:
            if p in o.touching:
                return p
        return self.region_of(cube, o.position)

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        """The top centre of the cube as it stands (a tipped cube is still taken from above), less the depth
        the robot's tool reaches into it."""
        o = state.objects[obj]
        depth = GRASP_DEPTH[self.agent(agent).robot]
        return (float(o.position[0]), float(o.position[1]), float(o.position[2] + CUBE_HEIGHT[obj] / 2 - depth))

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        if action.verb != "PICK" or not action.target:
            return []
        depth = GRASP_DEPTH[self.agent(agent).robot]
        cube, panel = action.obj, action.target
        o = state.objects[cube]
        h = CUBE_HEIGHT[cube]
        yaw = yaw_from_quat(o.quat)
        pick = Target(self.grasp_point(state, agent, cube), top_grasp_quats(yaw, SYMMETRY[cube], state.ee[agent][1]))
        dx, dy = SHARED_OFFSET.get((panel, agent), SHARED_OFFSET.get((panel, None), (0.0, 0.0)))
        place = Target((PANEL_X[panel] + dx, LINE_Y + dy, _support_top(panel) + h - depth + DROP_CLEARANCE))
        return [Phase(pick, grasp=cube), Phase(place, release=cube), Phase(home=True)]

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        out = []
        acting = False
        for agent, act in step.actions.items():
            if act.verb == WAIT:
                continue
            acting = True
            if act.verb != "PICK" or not act.target or not act.obj:
                out.append(f"{agent}'s ACTION must contain both PICK and PLACE")
                continue
            if act.target not in PANEL_X:
                out.append(f"{agent}'s ACTION is not valid, {act.target} is not a panel")
            elif act.obj in GOAL and act.target in TARGET_PANELS and act.target != GOAL[act.obj]:
                out.append(f"{agent}'s ACTION is not valid, {act.obj} cube can only be placed on "
                           f"{GOAL[act.obj]}, panel3, panel5, but not on {act.target}")
        out += hand_rules(state, step, self.objects)
        if not acting:
            out.append("You can't all WAIT. The task is not complete, at least one robot should be acting.")
        return out

    def success(self, state: SceneState) -> bool:
        return all(self._sorted(state, cube, panel) for cube, panel in GOAL.items())

    def unmet(self, state: SceneState) -> list[str]:
        return [f"{cube} is on {self._panel_of(state, cube)}, not on {panel} (each cube ends on its own panel, within "
                f"{SUCCESS_RADIUS} m of its centre)" for cube, panel in GOAL.items()
                if not self._sorted(state, cube, panel)]

    def _sorted(self, state: SceneState, cube: str, panel: str) -> bool:
        o = state.objects[cube]
        return math.hypot(o.position[0] - PANEL_X[panel], o.position[1] - LINE_Y) <= SUCCESS_RADIUS \
            or panel in o.touching

    def s_base(self, task: TaskSpec) -> int:
        where = tuple(self.region_of(c, task.objects[c].position) for c in self.objects)
        return len(_solve(where, self.objects))

    def expert_step(self, state: SceneState) -> Step | None:
        where = tuple(self._panel_of(state, c) for c in self.objects)
        moves = _solve(where, self.objects)
        if not moves:
            return None
        return Step({a.name: moves[0].get(a.name, Action(WAIT)) for a in self.agents})

    def describe(self, state: SceneState) -> str:
        lines = ["[Scene description]"]
        for cube in self.objects:
            panel = self._panel_of(state, cube)
            o = state.objects[cube]
            inside = panel in TARGET_PANELS and (
                panel in o.touching or math.hypot(o.position[0] - PANEL_X[panel], o.position[1] - LINE_Y) < 0.1)
            lines.append(f"{cube} is {'in' if inside else 'on'} {panel}")
        for a in self.agents:
            held = state.held.get(a.name)
            reach = [c for c in self.objects if self._panel_of(state, c) in REACH[a.name]]
            rest = [c for c in self.objects if c not in reach]
            lines.append(f"{a.name}'s gripper is {'holding ' + held if held else 'empty'}, can reach cubes: "
                         f"{', '.join(reach) or 'none'}, can't reach cubes: {', '.join(rest) or 'none'}")
        return "\n".join(lines)

    def parse_description(self, text: str) -> SceneState:
        """Cubes at their panels' centres (a cube "on" a target panel sits off its plate), grippers' holds;
        end effectors are not in the text and come back at the origin."""
        objects, held = {}, {}
        for line in text.splitlines():
            words = line.strip().split()
            if len(words) == 4 and words[0] in self.objects and words[2] in ("in", "on") and words[3] in PANEL_X:
                cube, panel = words[0], words[3]
                plate = panel in TARGET_PANELS
                inside = plate and words[2] == "in"
                z = (_support_top(panel) if inside else TABLE_TOP_Z) + CUBE_HEIGHT[cube] / 2
                y = LINE_Y + (0.0 if inside or not plate else PLATE_HALF[1] + 0.05)
                objects[cube] = ObjectState(np.array([PANEL_X[panel], y, z]), np.array([1.0, 0, 0, 0]),
                                            frozenset({panel} if inside else {"table"}))
            elif words and words[0].endswith("'s") and words[0][:-2] in REACH and "gripper is" in line:
                grip = line.split("gripper is", 1)[1].split(",", 1)[0].split()
                held[words[0][:-2]] = grip[1] if len(grip) > 1 and grip[0] == "holding" else None
        missing = [c for c in self.objects if c not in objects] + [a for a in REACH if a not in held]
        if missing:
            raise ValueError(f"scene description of {self.name} lacks {', '.join(missing)}")
        ee = {a: (np.zeros(3), np.array([1.0, 0, 0, 0])) for a in REACH}
        return SceneState(objects, held, ee)


def _moves_of(where: tuple[str, ...], cubes: tuple[str, ...]) -> list[dict[str, Action]]:
    """Every set of simultaneous moves: each robot moves at most one cube between two panels it reaches;
    no panel is touched by two robots; destinations are free and allowed for the cube."""
    occupied = set(where)
    per_robot: dict[str, list[tuple[int, str, str]]] = {}
    for agent, reach in REACH.items():
        options = [(None, None, None)]
        for i, p in enumerate(where):
            if p not in reach:
                continue
            for q in reach:
                if q == p or q in occupied:
                    continue
                if q in TARGET_PANELS and q != GOAL[cubes[i]]:
                    continue
                options.append((i, p, q))
        per_robot[agent] = options
    out = []
    for combo in itertools.product(*per_robot.values()):
        used: set[str] = set()
        moved: set[int] = set()
        ok = True
        acts = {}
        for agent, (i, p, q) in zip(per_robot, combo, strict=True):
            if i is None:
                continue
            if p in used or q in used or i in moved:
                ok = False
                break
            used |= {p, q}
            moved.add(i)
            acts[agent] = Action("PICK", cubes[i], q)
        if ok and acts:
            out.append(acts)
    return out


def _solve(where: tuple[str, ...], cubes: tuple[str, ...]) -> list[dict[str, Action]]:
    """Fewest rounds, then fewest moves, to put every cube on its own plate (Dijkstra over panel layouts)."""
    goal = tuple(GOAL[c] for c in cubes)
    frontier: list[tuple[int, int, int, tuple[str, ...]]] = [(0, 0, 0, where)]
    parent: dict[tuple[str, ...], tuple[tuple[str, ...], dict[str, Action]] | None] = {where: None}
    best: dict[tuple[str, ...], tuple[int, int]] = {where: (0, 0)}
    tie = itertools.count(1)
    while frontier:
        rounds, nmoves, _, layout = heapq.heappop(frontier)
        if best.get(layout, (rounds, nmoves)) < (rounds, nmoves):
            continue
        if layout == goal:
            path = []
            while parent[layout] is not None:
                layout, acts = parent[layout]
                path.append(acts)
            return path[::-1]
        for acts in _moves_of(layout, cubes):
            nxt = list(layout)
            for act in acts.values():
                nxt[cubes.index(act.obj)] = act.target
            nxt_t = tuple(nxt)
            cost = (rounds + 1, nmoves + len(acts))
            if cost < best.get(nxt_t, (math.inf, math.inf)):
                best[nxt_t] = cost
                parent[nxt_t] = (layout, acts)
                heapq.heappush(frontier, (*cost, next(tie), nxt_t))
    return []
