"""Arrange Cabinet (RoCoBench task_cabinet; facts section 7): Alice and Bob open and hold the cabinet's two doors
while Chad takes the mug and the cup out to their coasters. Low overlap: two regions.
Design, departures and calibration: README.md beside this file."""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco

from sim.families.arrange_cabinet import expert, rules, scene
from sim.families.arrange_cabinet import text as scene_text
from sim.families.arrange_cabinet.layout import CHAD_RAIL, DOORS, ITEMS, region_of, unalias
from sim.families.bodies import Hinged
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState
from sim.task import TaskSpec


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
    # Calibrated with RoCo against Table 1's "w/o S-Planner" row (DeepSeek-V3: 0.66): README.md, Calibration notes.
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
    texts = scene_text.TEXTS

    def _agent_names(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.agents)

    def build(self, spec: mujoco.MjSpec) -> None:
        scene.build(spec)

    def sample(self, seed: int) -> TaskSpec:
        """MeCoBench: the cabinet fixed, the mug and the cup at random inside it."""
        return scene.sample(self.name, seed)

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench: the cabinet at a random height and yaw, the mug and cup at its facts offsets (facts 7.4)."""
        return scene.sample_rocobench(self.name, seed)

    def region_of(self, obj: str, position: Point) -> str:
        return region_of(position)

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        """A handle's grasp site; an item's +x side at its middle height, less the depth the tool reaches in."""
        return rules.grasp_point(state, self.agent(agent).robot, agent, obj)

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        return rules.expand(state, self.agent(agent).robot, agent, action)

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        return rules.rule_violations(state, step, self.movable)

    def success(self, state: SceneState) -> bool:
        return rules.success(state)

    def unmet(self, state: SceneState) -> list[str]:
        return rules.unmet(state)

    def s_base(self, task: TaskSpec) -> int:
        """Pick both handles, open both doors, then one item per round (Chad alone may take them)."""
        return expert.s_base(task)

    def expert_step(self, state: SceneState) -> Step | None:
        return expert.expert_step(state, self._agent_names())

    def describe(self, state: SceneState) -> str:
        return scene_text.describe(state, self._agent_names())

    def parse_description(self, text: str) -> SceneState:
        """Doors open or closed (at their open angle or 0, hinged where a default cabinet has them), items inside
        a default cabinet, on their coasters or where the text says, grippers' positions and holds."""
        return scene_text.parse_description(text, self.name, self.movable, self._agent_names())

    def held_after(self, step: Step, held: Mapping[str, str]) -> dict[str, str]:
        """A handle stays held through OPEN and WAIT; PICK of a handle holds it; PICK ... PLACE leaves the hand
        empty."""
        out = dict(held)
        for a, act in step.actions.items():
            obj = unalias(act.obj)
            if act.verb == "PICK" and obj in DOORS and not act.target:
                out[a] = obj
            elif act.verb == "PICK" and act.target:
                out.pop(a, None)
        return out
