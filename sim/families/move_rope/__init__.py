"""Move Rope (RoCoBench task_rope; facts section 3): Alice and Bob lift a 0.72 m rope by its two ends, carry it
together over a wall whose pose each task draws, and lay it into a groove. High overlap: similarity by alpha.
Design, departures and calibration: README.md beside this file."""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco

from sim.families.bodies import CableEnd
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase, SceneParam
from sim.families.grammar import Grammar
from sim.families.move_rope import expert, rules, scene, text
from sim.families.move_rope.layout import (
    DEFAULT_PUSH,
    ENDS,
    GROOVE_WALLS,
    LINKS,
    PATH_POINTS,
    PUT_INSET,
    WALL_CLEARANCE,
    WALL_MISTAKE,
    grasp_point,
    put_point,
)
from sim.families.profile import ErrorModel, StandinProfile
from sim.families.subtasks import Measure
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState
from sim.task import TaskSpec


class MoveRope(Family):
    name = "move_rope"
    overlap = "high"
    agents = (
        AgentSpec("Alice", "ur5e_gripper", (-0.4, -0.2, 0.15), (-1.4, -0.4, 0.0), (1.6, 1.5, 1.0)),
        AgentSpec("Bob", "panda", (-0.5, 1.1, 0.10), (-1.3, 0.0, 0.0), (1.6, 1.5, 1.0)),
    )
    objects = ("rope",)
    bodies = (CableEnd(ENDS[0], "rope"), CableEnd(ENDS[1], "rope"))
    two_handed = ("rope",)
    touchable = ("rope",)  # facts 3.5: the rope may touch every link of both robots
    hand_clearance = {"obstacle_wall": WALL_CLEARANCE}
    obstacle_names = ("obstacle_wall",)
    # The push that curves the rope at reset (facts 3.4, step 5): the rope's pose alone does not say its shape.
    scene_params = (SceneParam("push_link", 1, LINKS - 2, DEFAULT_PUSH[0], integer=True),
                    SceneParam("push_force", 0.0, 2.0, DEFAULT_PUSH[1]))
    # The wall is compared by replaying the reference's paths against it (collision checking in alpha), at any
    # distance: a wall that moved off the cached paths leaves them reusable.
    obstacle_tolerance = math.inf
    grammar = Grammar(verbs=("PICK", "PUT", WAIT), path_verbs=("PICK", "PUT", WAIT), path_points=PATH_POINTS,
                      compound=None)
    # Calibrated with RoCo (Table 1's planner) against Table 1's "w/o S-Planner" row (DeepSeek-V3: 0.78), on
    # MeCoBench's walls: fix rate 0.075 gave plain RoCo 25/30 (the README's calibration table). On a lower wall range
    # tried first (centres 0.08 to 0.30) 0.057, the rate fitted on RoCoBench's walls, gave 19/30, 0.065 21, 0.075 23.
    # No poor plans: every round needs both robots acting, so neither an idle nor a postponed round passes the rules.
    standin = StandinProfile(errors=ErrorModel(0.95, 0.075), walls={"Alice": WALL_MISTAKE, "Bob": WALL_MISTAKE},
                             mistakes=("wall_collision", "lone_actor", "early_release", "missing_line"),
                             early_releases={ENDS[0]: ("PUT", "groove_left_end"), ENDS[1]: ("PUT", "groove_right_end")})
    evenness_threshold = 0.3
    support_bodies = ("table", "groove_bottom") + GROOVE_WALLS
    max_steps = 10  # facts 3.1: the runner means 5 rounds for the rope but misspells the option, so 10 apply
    memo = MemoDefaults(k=40, eta=0.1, tau=0.7)
    texts = text.TEXTS

    def build(self, spec: mujoco.MjSpec) -> None:
        scene.build(spec)

    def sample(self, seed: int) -> TaskSpec:
        """MeCoBench: a lower wall as well (draw_mecobench)."""
        return scene.sample(self.name, seed)

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench: the facts' ranges and draw order (draw_scene)."""
        return scene.sample_rocobench(self.name, seed)

    def shape_at_reset(self, model: mujoco.MjModel, data: mujoco.MjData, task: TaskSpec) -> int:
        """Facts 3.4 step 5: push one link up (the task's push), then let the rope settle; returns the steps."""
        return scene.shape_at_reset(model, data, self.stated(task).params)

    def refusal(self, state: SceneState) -> str | None:
        return rules.refusal(state)

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        return grasp_point(state.objects[obj].position)

    def put_point(self, groove_end: str, inset: float = PUT_INSET) -> Point:
        """Where an end is let go, inset inside its groove end."""
        return put_point(groove_end, inset)

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        return rules.expand(state, agent, action)

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        return rules.rule_violations(state, step, len(self.agents))

    def success(self, state: SceneState) -> bool:
        return rules.success(state)

    def unmet(self, state: SceneState) -> list[str]:
        return rules.unmet(state)

    def s_base(self, task: TaskSpec) -> int:
        return expert.s_base(task)

    def expert_step(self, state: SceneState) -> Step | None:
        """None once the task succeeds; otherwise the expert's PICK or PUT of both ends."""
        if self.success(state):
            return None
        return expert.expert_step(state, tuple(a.name for a in self.agents))

    def measures(self, step: Step) -> dict[str, Measure]:
        return rules.measures(step)

    def held_after(self, step: Step, held: Mapping[str, str]) -> dict[str, str]:
        out = dict(held)
        for a, act in step.actions.items():
            if act.verb == "PICK" and act.obj:
                out[a] = act.obj
            elif act.verb == "PUT":
                out.pop(a, None)
        return out

    def idle_action(self, state: SceneState, agent: str) -> Action:
        x, y, z = (round(float(v), 3) for v in state.ee[agent][0])
        return Action(WAIT, path=((x, y, z),) * self.grammar.path_points)

    def describe(self, state: SceneState) -> str:
        return text.describe(state, tuple(a.name for a in self.agents))

    def parse_description(self, text_: str) -> SceneState:
        return text.parse_description(text_, self.name, tuple(a.name for a in self.agents))
