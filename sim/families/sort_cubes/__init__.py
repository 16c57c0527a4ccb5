"""Sort Cubes (RoCoBench task_sort; facts section 5): three arms with disjoint reach along a 7-panel line sort
three cubes onto their own coloured plates, handing over through the shared panels 3 and 5. Low overlap.
Design, departures and calibration: README.md beside this file."""

from __future__ import annotations

import mujoco

from sim.families.family import AgentSpec, Family, MemoDefaults, Phase
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.families.sort_cubes import expert, rules, scene, text
from sim.families.sort_cubes.layout import GOAL, REGION_X, SUCCESS_RADIUS, is_sorted, panel_of, region_of
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState
from sim.task import TaskSpec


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
    # Calibrated with RoCo against Table 1's "w/o S-Planner" row: README.md, "Calibration notes".
    standin = StandinProfile(
        errors=ErrorModel(0.9, 0.12, 0.1, 0.05), mistakes=("wrong_target", "unreachable_pick", "missing_line"),
        wrong_targets={cube: tuple(sorted(p for c, p in GOAL.items() if c != cube)) for cube in GOAL},
        poor=("detour",), detours=dict.fromkeys(GOAL, ("panel3", "panel5")),
        silent=("misplaced",), misplacements=dict.fromkeys(GOAL, tuple(REGION_X)))
    support_bodies = ("table", "panel2", "panel4", "panel6")
    memo = MemoDefaults(k=50, eps=0.05)
    texts = text.TEXTS

    def build(self, spec: mujoco.MjSpec) -> None:
        scene.build(spec)

    def sample(self, seed: int) -> TaskSpec:
        """MeCoBench: the cubes in three of the four regions, each at a random position and yaw inside its own."""
        return scene.sample(self.name, self.objects, seed)

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench: each cube at the centre of a free panel of its far list (facts 5.4), at a random yaw."""
        return scene.sample_rocobench(self.name, self.objects, seed)

    def region_of(self, obj: str, position: Point) -> str:
        """Pi's seven regions: a plate (its top, widened by a cube's half width), else the region between or
        beside the plates it falls in along the line, named by that region's panel."""
        return region_of(position)

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        """The top centre of the cube as it stands, less the depth the robot's tool reaches into it."""
        return rules.grasp_point(state, self.agent(agent).robot, obj)

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        return rules.expand(state, agent, self.agent(agent).robot, action)

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        return rules.rule_violations(state, step, self.objects)

    def success(self, state: SceneState) -> bool:
        return all(is_sorted(state, cube, panel) for cube, panel in GOAL.items())

    def unmet(self, state: SceneState) -> list[str]:
        return [f"{cube} is on {panel_of(state, cube)}, not on {panel} (each cube ends on its own panel, within "
                f"{SUCCESS_RADIUS} m of its centre)" for cube, panel in GOAL.items()
                if not is_sorted(state, cube, panel)]

    def s_base(self, task: TaskSpec) -> int:
        return expert.s_base(task, self.objects)

    def expert_step(self, state: SceneState) -> Step | None:
        return expert.expert_step(state, tuple(a.name for a in self.agents), self.objects)

    def describe(self, state: SceneState) -> str:
        return text.describe(state, tuple(a.name for a in self.agents), self.objects)

    def parse_description(self, text_: str) -> SceneState:
        return text.parse_description(text_, self.name, self.objects)
