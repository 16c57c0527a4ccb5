"""Pack Grocery (RoCoBench task_pack; facts section 2): two arms put six groceries into the slots of a bin.
Design, departures and calibration: README.md beside this file."""

from __future__ import annotations

import mujoco

from sim.families.family import AgentSpec, Family, MemoDefaults, Phase
from sim.families.grammar import Grammar
from sim.families.pack_grocery import expert, rules, scene
from sim.families.pack_grocery import text as scene_text
from sim.families.pack_grocery.layout import ITEMS, WALL_MISTAKE_BOX, grasp_point
from sim.families.profile import ErrorModel, StandinProfile
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState
from sim.task import TaskSpec


class PackGrocery(Family):
    name = "pack_grocery"
    overlap = "high"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.2, -0.07, 0.15), (-1.3, -0.4, 0.0), (1.6, 1.5, 1.0)),
        AgentSpec("Bob", "panda", (-0.2, 1.05, 0.10), (-1.3, 0.0, 0.0), (1.6, 1.5, 1.0)),
    )
    objects = tuple(ITEMS)
    grammar = Grammar(verbs=("PICK", "PLACE", WAIT), path_verbs=("PICK", "PLACE", WAIT), path_points=4)
    # Calibrated against the paper's "MeCo without S-Planner" row (DeepSeek-V3: 0.24): README.md, Calibration notes.
    standin = StandinProfile(errors=ErrorModel(0.9, 0.12, 0.1), walls=WALL_MISTAKE_BOX,
                             mistakes=("wall_collision", "robot_collision", "too_high", "missing_line"),
                             poor=("idle_round",))
    evenness_threshold = 0.19
    support_bodies = ("table", "bin")
    # eta: key points every tenth of the reference path keep an S-Planner PATH as even as the validator wants.
    memo = MemoDefaults(k=30, eta=0.1, tau=0.85)
    texts = scene_text.TEXTS

    def build(self, spec: mujoco.MjSpec) -> None:
        scene.build(spec)

    def sample(self, seed: int) -> TaskSpec:
        return scene.sample(self.name, seed)

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        return grasp_point(state, obj)

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        return rules.expand(state, agent, action)

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        return rules.rule_violations(state, step, self.objects)

    def success(self, state: SceneState) -> bool:
        return rules.success(state)

    def unmet(self, state: SceneState) -> list[str]:
        return rules.unmet(state)

    def s_base(self, task: TaskSpec) -> int:
        return expert.s_base(task)

    def expert_step(self, state: SceneState) -> Step | None:
        return expert.expert_step(self, state)

    def describe(self, state: SceneState) -> str:
        return scene_text.describe(state, tuple(a.name for a in self.agents))

    def parse_description(self, text: str) -> SceneState:
        return scene_text.parse_description(text, tuple(a.name for a in self.agents), self.name)
