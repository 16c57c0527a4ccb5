"""Make Sandwich (RoCoBench task_sandwich, facts section 4): Chad and Dave stack eight foods into a recipe on a
cutting board, each reaching only its own side of the table.
Design, departures and calibration: README.md beside this file."""

from __future__ import annotations

import mujoco

from sim.families.family import AgentSpec, Family, MemoDefaults, Phase
from sim.families.grammar import Grammar
from sim.families.make_sandwich import expert, layout, rules, scene
from sim.families.make_sandwich import text as scene_text
from sim.families.make_sandwich.layout import BOARD, FOODS, TABLE, recipe_of, recipe_options, stacked_count
from sim.families.profile import ErrorModel, StandinProfile
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState
from sim.task import TaskSpec


class MakeSandwich(Family):
    name = "make_sandwich"
    overlap = "low"
    agents = (
        AgentSpec("Chad", "ur5e_suction", (-0.1, -0.2, 0.10), (-0.1, -0.2, 0.16), (1.3, 0.7, 1.0)),
        AgentSpec("Dave", "humanoid_arm", (0.2, 1.06, 0.17), (-1.4, 0.3, 0.16), (0.1, 1.5, 1.0)),
    )
    objects = FOODS
    grammar = Grammar(verbs=("PICK", "PUT", WAIT), compound=None)
    # Calibrated with RoCo on MeCoBench's scenes against Table 1's "w/o S-Planner" row (DeepSeek-V3: 0.62):
    # README.md, "Calibration notes".
    standin = StandinProfile(
        errors=ErrorModel(0.8, 0.8, 0.05, 0.1),
        mistakes=("wrong_target", "unreachable_pick", "early_release", "missing_line"),
        wrong_targets={f: tuple(t for t in (BOARD, *FOODS) if t != f) for f in FOODS},
        early_releases=dict.fromkeys(FOODS, ("PUT", BOARD)), poor=("idle_round", "postponed"),
        silent=("misplaced",), misplacements=dict.fromkeys(FOODS, (TABLE,)))
    support_bodies = (TABLE, BOARD)
    memo = MemoDefaults(k=700)
    constraint_options = recipe_options()
    texts = scene_text.TEXTS

    def build(self, spec: mujoco.MjSpec) -> None:
        scene.build(spec)

    def sample(self, seed: int) -> TaskSpec:
        """MeCoBench's scenes (paper, appendix "Make Sandwich"): scene.sample."""
        return scene.sample(self.name, seed)

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench's scenes (facts 4.4): scene.sample_rocobench."""
        return scene.sample_rocobench(self.name, seed)

    # ---------------------------------------------------------------------------------------- the scene's facts

    def region_of(self, obj: str, position: Point) -> str:
        """Pi's three regions (paper, appendix): left of the board, the board or the stack on it, its right."""
        return layout.region_of(position)

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        return rules.grasp_point(state, obj)

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        return rules.expand(state, agent, action)

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        """Facts 4.5's task checks, then the hands' rules."""
        return rules.rule_violations(state, step)

    def success(self, state: SceneState) -> bool:
        """Facts 4.6: every recipe item rests on the one before it, the first on the board, none held."""
        return stacked_count(state) == len(recipe_of(state.constraints))

    def unmet(self, state: SceneState) -> list[str]:
        recipe, done = recipe_of(state.constraints), stacked_count(state)
        if done == len(recipe):
            return []
        return [f"the stack holds {done} of the recipe's {len(recipe)} items: {recipe[done]} is not on "
                f"{recipe[done - 1] if done else BOARD} (each item on the one before it, the first on {BOARD})"]

    # ------------------------------------------------------------------------------------------------ the expert

    def expert_step(self, state: SceneState) -> Step | None:
        return expert.expert_step(state, self.agents)

    def s_base(self, task: TaskSpec) -> int:
        return expert.s_base(task, self.agents)

    # --------------------------------------------------------------------------------------------- scene text

    def describe(self, state: SceneState) -> str:
        return scene_text.describe(state, tuple(a.name for a in self.agents))

    def describe_for(self, state: SceneState, agent: str) -> str:
        """Facts 4.7: an agent sees only the foods on its side, on the board or the stack, and in the hands."""
        return scene_text.describe_for(state, tuple(a.name for a in self.agents), agent)

    def parse_description(self, text: str) -> SceneState:
        """Foods back at their side's middle, on the board (or stack, each atop the one it names) or in a hand;
        a partial view's unseen foods lie on the other side. End effectors come back at the origin."""
        return scene_text.parse_description(text, self.name, tuple(a.name for a in self.agents))
