"""Sweep Floor (RoCoBench task_sweep; facts section 6): Alice's dustpan and Bob's broom, welded from t = 0, sweep
three cubes into a trash bin. Low overlap with one region (paper, appendix: the table cannot be partitioned).
Design, departures and calibration: README.md beside this file."""

from __future__ import annotations

from collections.abc import Mapping

import mujoco
import numpy as np

from sim.families.bodies import Welded
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase
from sim.families.grammar import Grammar
from sim.families.profile import ErrorModel, StandinProfile
from sim.families.sweep_floor import expert, layout, rules, scene
from sim.families.sweep_floor import text as scene_text
from sim.families.sweep_floor.layout import BROOM_IN_TCP, CUBES, PAN_IN_TCP, PAN_ORIGIN_TCP, WELD_SOLREF, pt
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState
from sim.task import TaskSpec


class SweepFloor(Family):
    name = "sweep_floor"
    overlap = "low"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.2, -0.2, 0.15), (-1.3, -0.4, 0.0), (1.6, 1.5, 1.0)),
        AgentSpec("Bob", "panda", (0.6, 1.02, 0.10), (-1.3, 0.0, 0.0), (1.6, 1.5, 1.0)),
    )
    objects = CUBES
    bodies = (Welded("dustpan", "Alice", pt(PAN_ORIGIN_TCP), PAN_IN_TCP, WELD_SOLREF),
              Welded("broom", "Bob", (0.0, 0.0, 0.0), BROOM_IN_TCP, WELD_SOLREF))
    grammar = Grammar(verbs=("MOVE", "SWEEP", "DUMP", WAIT), compound=None)
    # Calibrated with RoCo against Table 1's "w/o S-Planner" row on Sweep Floor (DeepSeek-V3: 0.52); the fix rates
    # measured: README.md. An LLM here gives the round's one action to both robots or leaves a robot out.
    standin = StandinProfile(errors=ErrorModel(0.9, 0.23, 0.1), mistakes=("copied_action", "missing_line"),
                             poor=("idle_round",))
    support_bodies = ("table", "trash_bin")
    memo = MemoDefaults(k=9, eps=0.05)
    texts = scene_text.TEXTS
    # The broom pushes cubes and the dustpan carries them (facts 6.5's allowed contacts).
    tool_contacts = {"broom": CUBES, "dustpan": CUBES}

    def build(self, spec: mujoco.MjSpec) -> None:
        """The bin, the cubes, the dustpan and the broom (scene.py)."""
        scene.build(spec)

    def sample(self, seed: int) -> TaskSpec:
        """Facts 6.4: three of the four rectangles without replacement, then per cube x, y and yaw."""
        return scene.sample(seed, self.name)

    def region_of(self, obj: str, position: Point) -> str:
        """One region, the table (paper, appendix); a cube submitted inside the bin lies outside it."""
        return "trash_bin" if layout.in_bin(position) else "table"

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        """Only the tools are ever held, welded at reset where the tcp is."""
        return pt(state.ee[agent][0])

    # -- where things are ---------------------------------------------------------------------------------

    def where(self, state: SceneState, cube: str) -> str:
        """"dustpan", "trash_bin", "table", or "lost" (fallen off the table)."""
        return layout.where(state, cube)

    def move_target(self, state: SceneState, agent: str, cube: str) -> Point:
        """The tcp position of a MOVE to `cube`: Alice's dustpan in front of it, Bob's broom behind it."""
        return layout.move_target(state, agent, cube)

    def at_cube(self, state: SceneState, agent: str, cube: str) -> bool:
        """The agent's tool is at its MOVE pose for `cube`: what SWEEP waits for."""
        return layout.at_cube(state, agent, cube)

    def tool_site(self, state: SceneState, agent: str) -> np.ndarray:
        """The tool's reference site (facts 6.7: dustpan_rim, broom_bottom)."""
        return layout.tool_site(state, agent)

    # -- actions ------------------------------------------------------------------------------------------

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        """The phases of MOVE, SWEEP and DUMP (rules.py)."""
        return rules.expand(state, agent, action)

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        """Facts 6.5's task checks, and who may SWEEP and DUMP (the tool's holder)."""
        return rules.rule_violations(state, step)

    def success(self, state: SceneState) -> bool:
        """Facts 6.6: every cube within 0.2 m (3-D) of the bin floor's centre."""
        return rules.success(state)

    def unmet(self, state: SceneState) -> list[str]:
        """Each cube still too far from the bin floor's centre, with its distance."""
        return rules.unmet(state)

    def s_base(self, task: TaskSpec) -> int:
        """MOVE and SWEEP per cube on the table, then one DUMP."""
        return expert.s_base(task)

    def expert_step(self, state: SceneState) -> Step | None:
        """Nearest cube to Alice first: both MOVE, Bob SWEEPs while Alice WAITs; then Alice DUMPs."""
        return expert.expert_step(state)

    def held_after(self, step: Step, held: Mapping[str, str]) -> dict[str, str]:
        """The tools stay welded whatever the robots do."""
        return dict(held)

    # -- scene text ---------------------------------------------------------------------------------------

    def describe(self, state: SceneState) -> str:
        """Cubes where they lie, grippers with their tools and the cubes in front of them (text.py)."""
        return scene_text.describe(state, tuple(a.name for a in self.agents))

    def parse_description(self, text: str) -> SceneState:
        """Cubes, grippers and tools back from the text (the stand-in plans from it)."""
        return scene_text.parse_description(text, self.name, tuple(a.name for a in self.agents))
