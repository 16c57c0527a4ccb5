"""The family interface: everything the engine may know about a task family, so that adding a family
touches no engine code."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from sim.errors import UnknownName
from sim.families.bodies import Body
from sim.families.grammar import Grammar
from sim.families.profile import StandinProfile
from sim.families.subtasks import Measure, Subtask, pick_place_held_after, pick_place_measures, subtasks_of
from sim.plan import WAIT, Action, Point, Step
from sim.state import SceneState
from sim.task import SAMPLERS, ObjectPose, TaskSpec

if TYPE_CHECKING:  # only `build` meets MuJoCo: the registry and a family's facts load without it
    import mujoco


@dataclass(frozen=True)
class AgentSpec:
    """One robot of a family's cell: the agent's name, its robot model (on its rail, or without it: a fixed
    base), where its mount sits, its reach box, and the rail's travel where a cell widens it (facts 13)."""

    name: str
    robot: str
    mount: tuple[float, float, float]
    reach_lo: tuple[float, float, float]
    reach_hi: tuple[float, float, float]
    rail: bool = True
    rail_range: tuple[float, float] | None = None  # [m] the rail's travel in this cell, if not the robot's own

    @property
    def prefix(self) -> str:
        return self.name.lower() + "/"

    def reaches(self, p_world: Point | np.ndarray) -> bool:
        p = np.asarray(p_world, dtype=float)
        return bool(np.all(p >= self.reach_lo) and np.all(p <= self.reach_hi))


@dataclass(frozen=True)
class Target:
    """An end-effector goal. `quats` are the acceptable orientations, best first (object symmetries);
    None keeps the orientation the end effector has when the phase starts."""

    position: tuple[float, float, float]
    quats: tuple[tuple[float, float, float, float], ...] | None = None


@dataclass(frozen=True)
class Phase:
    """One sub-plan of an action: move to `target` (or home, or stay) through `waypoints`, then grasp or
    release. Phases of all robots with the same index run together."""

    target: Target | None = None
    waypoints: tuple[Point, ...] = ()
    grasp: str | None = None
    release: str | None = None
    home: bool = False


@dataclass(frozen=True)
class SceneParam:
    """A scene choice that is not a pose (Move Rope's push that curves the rope): a task states it in
    `TaskSpec.params`, so that a scene is its spec. `lo` .. `hi` is what a request may give."""

    name: str
    lo: float
    hi: float
    default: float
    integer: bool = False


@dataclass(frozen=True)
class MemoDefaults:
    """The MeCo parameters of a family (paper, section 4 and appendix)."""

    k: int
    eps: float = 0.05
    eta: float = 0.25
    tau: float | None = None


@dataclass(frozen=True)
class PromptTexts:
    """The fixed texts an LLM prompt for this family needs; scene text is produced from a SceneState."""

    task_context: str
    action_options: str
    output_example: str  # the NAME ... ACTION ... lines under RoCo's output format (worker/llm/prompts.py)
    path_instruction: str = ""
    path_notes: str = ""  # after the generic PATH guide: what a PATH must keep clear of in this cell
    agent_goals: dict[str, str] = field(default_factory=dict)
    agent_note: str = ""  # a rule every agent's dialog prompt repeats (facts 11.2)


class Family(ABC):
    """A task family: one cell layout, its objects, its action vocabulary, rules and success test."""

    name: ClassVar[str]
    overlap: ClassVar[str]  # "low" (region point mapping) or "high" (reuse ratio alpha)
    agents: ClassVar[tuple[AgentSpec, ...]]
    objects: ClassVar[tuple[str, ...]]  # free bodies a task places (TaskSpec.objects names every one)
    bodies: ClassVar[tuple[Body, ...]] = ()  # movable bodies no task places: hinged, welded at reset, cable ends
    two_handed: ClassVar[tuple[str, ...]] = ()  # objects two robots may hold at once (Move Rope's rope)
    grammar: ClassVar[Grammar]
    standin: ClassVar[StandinProfile] = StandinProfile()
    evenness_threshold: ClassVar[float] = 1.0
    support_bodies: ClassVar[tuple[str, ...]] = ("table",)
    objects_may_touch: ClassVar[bool] = True
    max_steps: ClassVar[int] = 10
    # Raised when the family's rules or scene change in a way its compiled model does not show (the twin's
    # fingerprint covers the model, the robots' limits and the validator): entries validated before go stale.
    version: ClassVar[int] = 1
    memo: ClassVar[MemoDefaults]
    texts: ClassVar[PromptTexts]
    # Where a submitted object's origin may be [m]: above the table top, inside its edges (facts 1.1).
    workspace: ClassVar[tuple[Point, Point]] = ((-1.6, 0.1, 0.15), (1.6, 0.9, 0.75))
    # Obstacles a task may place (Move Rope's wall): `build` adds each as a mocap body, or a body with a free
    # joint, named like it; reset puts it at the task's pose, or leaves it where `build` put it.
    obstacle_names: ClassVar[tuple[str, ...]] = ()
    obstacle_tolerance: ClassVar[float] = 0.02  # [m] (+0.1 m per rad of yaw) obstacles further apart: not similar
    constraint_options: ClassVar[tuple[str, ...]] = ()  # constraints a task may name (Make Sandwich's recipe)
    # Everything else the twin's reset depends on: `sample` draws each, a task states each (TaskSpec.params).
    scene_params: ClassVar[tuple[SceneParam, ...]] = ()
    # Movable bodies every robot may touch in planning, held or not (facts 3.5: the rope, dragged by both arms).
    touchable: ClassVar[tuple[str, ...]] = ()
    # Fixed bodies or obstacles the robots' hands keep further from than the planning margin [m] (facts 3.2: 0.1
    # between Move Rope's wall and the grippers), in planning and in every check of a path.
    hand_clearance: ClassVar[Mapping[str, float]] = {}
    # Movable bodies a held tool may touch in planning, and move in physics without shoving them (facts 6.5: the
    # broom pushes cubes, the dustpan carries them): tool -> bodies.
    tool_contacts: ClassVar[Mapping[str, tuple[str, ...]]] = {}

    @property
    def verbs(self) -> tuple[str, ...]:
        return self.grammar.verbs

    @property
    def path_mode(self) -> bool:
        """Actions carry PATHs (facts 8.1): the PATH checks and prompt texts apply."""
        return bool(self.grammar.path_verbs)

    @property
    def movable(self) -> tuple[str, ...]:
        """Every body the twin grasps, reports and carries: the task's objects, then the other bodies."""
        return self.objects + tuple(b.name for b in self.bodies)

    def agent(self, name: str) -> AgentSpec:
        for a in self.agents:
            if a.name == name:
                return a
        raise UnknownName("agent", name, [a.name for a in self.agents])

    @abstractmethod
    def build(self, spec: mujoco.MjSpec) -> None:
        """Add the fixed scene, every object (a body with a free joint named like it), the bodies of `bodies`
        and the obstacles of `obstacle_names`."""

    @abstractmethod
    def sample(self, seed: int) -> TaskSpec:
        """The family's seeded MeCoBench scene: the same seed gives the same TaskSpec."""

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench's seeded scene, for a family whose MeCoBench scenes differ from it; default: the same."""
        return self.sample(seed)

    def draw(self, seed: int, sampler: str = SAMPLERS[0]) -> TaskSpec:
        """A seeded scene of the named sampler (SAMPLERS)."""
        if sampler not in SAMPLERS:
            raise UnknownName("sampler", sampler, list(SAMPLERS))
        return self.sample(seed) if sampler == SAMPLERS[0] else self.sample_rocobench(seed)

    @abstractmethod
    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        """Turn one robot's action into its phases (target poses, waypoints, grasp/release, home)."""

    @abstractmethod
    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        """Broken task rules of a step, as RoCoBench-style messages that name the robot."""

    @abstractmethod
    def success(self, state: SceneState) -> bool:
        """The family's success rule on a (final) state."""

    def unmet(self, state: SceneState) -> list[str]:
        """What the success rule still finds wrong on `state`, a line an object, naming it and the rule: why a
        failed task failed (its error), never shown to the LLM. A family without its own says only that."""
        return [] if self.success(state) else [f"{self.name}'s success rule does not hold"]

    @abstractmethod
    def expert_step(self, state: SceneState) -> Step | None:
        """A correct next step from this state, or None when the task is done."""

    @abstractmethod
    def describe(self, state: SceneState) -> str:
        """The [Scene description] text of a prompt."""

    @abstractmethod
    def parse_description(self, text: str) -> SceneState:
        """The inverse of describe, as far as the text tells: what the offline LLM stand-in plans from."""

    @abstractmethod
    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        """Where the agent's end-effector site must be [m, world] to grasp `obj` as it lies in `state`: the PICK
        target, and what the twin measures a weld against (it refuses one further than GRASP_TOL)."""

    def stated(self, spec: TaskSpec) -> TaskSpec:
        """`spec` with every scene parameter stated: as given, else as its scene seed draws it (an entry stored
        before parameters were stated), else the default; the twin, the identity key and the cache see this."""
        if not self.scene_params or all(p.name in spec.params for p in self.scene_params):
            return spec
        drawn = self.sample(spec.seed).params if spec.seed is not None else {}
        return replace(spec, params={p.name: spec.params.get(p.name, drawn.get(p.name, p.default))
                                     for p in self.scene_params})

    def shape_at_reset(self, model: mujoco.MjModel, data: mujoco.MjData, task: TaskSpec) -> int:
        """Physics the family runs at reset once the task's objects are placed, before the scene settles (facts
        3.4: a push that curves a cable); returns the physics steps taken. Default: none."""
        return 0

    def refusal(self, state: SceneState) -> str | None:
        """Why a settled scene cannot be planned, in the family's terms (Move Rope: an end hanging off the table,
        which no gripper takes from above); None: it can."""
        return None

    def region_of(self, obj: str, position: Point) -> str | None:
        """Low-overlap families: the region an object position falls in (for the point mapping Pi)."""
        return None

    def obstacle_region(self, name: str, pose: ObjectPose) -> str | None:
        """A family that compares obstacles by region says where one stands; None: by obstacle_tolerance."""
        return None

    def measures(self, step: Step) -> dict[str, Measure]:
        """What the reuse ratio alpha measures in a reference step, per robot, whatever the scene."""
        return pick_place_measures(step)

    def subtasks(self, step: Step, state: SceneState) -> dict[str, Subtask]:
        """The step's measures on the state it starts from (a family says its measures, not this)."""
        return subtasks_of(self.measures(step), state)

    def held_after(self, step: Step, held: Mapping[str, str]) -> dict[str, str]:
        """Which robot holds which object after the step, from who held what before it."""
        return pick_place_held_after(step, held)

    def idle_action(self, state: SceneState, agent: str) -> Action:
        """WAIT, with a PATH that stays put where a WAIT takes one."""
        if not self.grammar.takes_path(WAIT):
            return Action(WAIT)
        x, y, z = (round(float(v), 3) for v in state.ee[agent][0])
        return Action(WAIT, path=((x, y, z),) * self.grammar.path_points)

    @abstractmethod
    def s_base(self, task: TaskSpec) -> int:
        """The baseline step count of a task (selective caching admits a plan only if S <= S_base): the
        number of rounds the expert policy needs for this scene, computed without physics."""

    def describe_for(self, state: SceneState, agent: str) -> str:
        """The [Scene description] one agent's dialog prompt shows: its partial view (facts 4.7); default: all."""
        return self.describe(state)
