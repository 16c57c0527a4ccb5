"""What the API takes: requests are checked here against the family's facts, down to every number and name, so
nothing malformed reaches a worker; a failed check is a 422 whose message names the field. Responses are in
service/public.py."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Annotated, Any, Literal, TypeAlias

from pydantic import BaseModel, ConfigDict, Field, model_validator

from service.families import families
from service.public import Pose
from sim.names import ABLATIONS, PLANNERS, SCENARIO_ALIASES, SCENARIO_MODES
from sim.task import SAMPLERS

FamilyName: TypeAlias = Literal[tuple(sorted(families()))]  # type: ignore[valid-type]
# the LLM planners, and "expert": the family's hand-written planner (no LLM; how a cache is built for a benchmark)
PlannerName = Literal[PLANNERS]  # type: ignore[valid-type]
Name = Annotated[str, Field(min_length=1, max_length=64)]
JointValue = Annotated[float, Field(allow_inf_nan=False, ge=-100, le=100)]
Fraction = Annotated[float, Field(gt=0, le=1, allow_inf_nan=False)]
MAX_OBJECTS = 32
MAX_STEPS = 64
MAX_POINTS = 20_000  # trajectory points of one step


def _check_poses(field: str, poses: Mapping[str, Pose], known: Sequence[str], lo: Sequence[float],
                 hi: Sequence[float], require_all: bool) -> None:
    unknown = sorted(set(poses) - set(known))
    if unknown:
        raise ValueError(f"{field}: unknown name(s) {', '.join(unknown)}; this family has: "
                         f"{', '.join(known) or 'none'}")
    missing = [n for n in known if n not in poses]
    if require_all and missing:
        raise ValueError(f"{field}: missing {', '.join(missing)} (every object of the family needs a pose)")
    for name, pose in poses.items():
        for axis, v, a, b in zip("xyz", pose.position, lo, hi, strict=True):
            if not a <= v <= b:
                raise ValueError(f"{field}.{name}.position: {axis}={v:g} is outside the table ({a:g} .. {b:g})")


def _check_params(params: dict[str, float], known: dict[str, dict[str, float | bool]], seeded: bool) -> None:
    if params and seeded:
        raise ValueError("params: a scene_seed draws the scene parameters; give them with objects only")
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ValueError(f"params: unknown name(s) {', '.join(unknown)}; this family has: {', '.join(known) or 'none'}")
    for name, v in params.items():
        lo, hi = known[name]["lo"], known[name]["hi"]
        if not lo <= v <= hi:
            raise ValueError(f"params.{name}: {v:g} is outside {lo:g} .. {hi:g}")
        if known[name]["integer"] and v != int(v):
            raise ValueError(f"params.{name}: {v:g} must be a whole number")


class SceneCreate(BaseModel):
    """A scene of a family: either a seeded one, or every object's pose."""

    model_config = ConfigDict(extra="forbid")
    family: FamilyName
    scene_seed: Annotated[int, Field(ge=0, le=2**31 - 1)] | None = None
    objects: Annotated[dict[Name, Pose], Field(max_length=MAX_OBJECTS)] | None = None
    obstacles: Annotated[dict[Name, Pose], Field(max_length=MAX_OBJECTS)] = Field(default_factory=dict)
    constraints: Annotated[list[Annotated[str, Field(max_length=128)]], Field(max_length=16)] = Field(
        default_factory=list)
    params: Annotated[dict[Name, Annotated[float, Field(allow_inf_nan=False)]], Field(max_length=16)] = Field(
        default_factory=dict, description="the family's scene parameters that are not poses (Move Rope: push_link, "
                                          "push_force, the push that curves the rope); with objects only, a "
                                          "parameter left out takes the family's default")
    start_state: Annotated[dict[Name, Annotated[list[JointValue], Field(max_length=16)]],
                           Field(max_length=8)] = Field(
        default_factory=dict, description="where robots stand when the task starts, per robot: its joint positions "
                                          "in the order a plan's trajectory names its joints, rail first [rad, m]; "
                                          "a robot not named starts at home. The plan starts there")
    memoize: bool = Field(True, description="false: plain LLM planning, the cache is neither read nor written")
    search_cache: bool = Field(True, description="false: plan with the LLM, then offer the result to the cache "
                                                 "(warming a cache)")

    @model_validator(mode="after")
    def _fits_family(self) -> SceneCreate:
        fam = families()[self.family]
        if (self.scene_seed is None) == (self.objects is None):
            raise ValueError("give exactly one of scene_seed and objects")
        lo, hi = fam.workspace
        if self.objects is not None:
            _check_poses("objects", self.objects, fam.objects, lo, hi, require_all=True)
        _check_poses("obstacles", self.obstacles, fam.obstacle_names, lo, hi, require_all=False)
        bad = [c for c in self.constraints if c not in fam.constraint_options]
        if bad:
            raise ValueError(f"constraints: unknown {', '.join(bad)}; this family has: "
                             f"{', '.join(fam.constraint_options) or 'none'}")
        _check_params(self.params, fam.scene_params, seeded=self.scene_seed is not None)
        for robot, q in self.start_state.items():
            if robot not in fam.controller_joints:
                raise ValueError(f"start_state: unknown robot {robot}; this family has: {', '.join(fam.agents)}")
            joints = list(fam.controller_joints[robot])
            if len(q) != len(joints):
                raise ValueError(f"start_state.{robot}: {len(q)} joint positions for its {len(joints)} joints "
                                 f"({', '.join(joints)})")
        return self

    def spec_dict(self) -> dict[str, Any]:
        """The TaskSpec (sim.task) as a dict; a seeded scene's objects are filled in by the worker."""
        robots = {"start_state": {r: list(q) for r, q in self.start_state.items()}} if self.start_state else {}
        if self.objects is None:
            return {"family": self.family, "scene_seed": self.scene_seed, **robots}
        out: dict[str, Any] = {"family": self.family, **robots, "objects": {
            n: {"position": p.position, "yaw": p.yaw % (2 * math.pi)} for n, p in self.objects.items()}}
        if self.obstacles:
            out["obstacles"] = {n: {"position": p.position, "yaw": p.yaw} for n, p in self.obstacles.items()}
        if self.constraints:
            out["constraints"] = list(self.constraints)
        if self.params:
            out["params"] = dict(self.params)
        return out


class TaskCreate(SceneCreate):
    """A task: the scene, and how to plan it."""

    planner: PlannerName = Field("central", description="the LLM planner (central, roco, hmas2, react), or "
                                                       "expert: the family's own hand-written planner, no LLM")
    seed: Annotated[int, Field(ge=0, le=2**31 - 1, description="the seed of every random choice while planning "
                                                               "(IK restarts, OMPL); the same task, seed and LLM "
                                                               "answers give the same plan")] = 0
    memoize: bool = Field(True, description="false: plain LLM planning, the cache is neither read nor written")
    search_cache: bool = Field(True, description="false: plan with the LLM, then offer the result to the cache "
                                                 "(warming a cache)")
    admit: bool = Field(True, description="false: use the cache but do not offer this task to it (a benchmark "
                                          "keeps its warm cache as it was)")
    ablation: Literal[ABLATIONS] | None = Field(  # type: ignore[valid-type]
        None, description="leave one MeCo mechanism out (the paper's ablations): no-similarity (the nearest cached "
                          "task is the reference, untested), no-splanner (the reference's plan replayed as it is, "
                          "the LLM continuing where a step fails), no-continuous (after an S-Planner failure the "
                          "LLM starts over), no-selective (every success admitted, no S <= S_base test and no "
                          "de-duplication); our own variants: no-splanner-example (a hit goes to the LLM with the "
                          "reference plan as an example), no-selective-fifo (every success admitted, FIFO at k)")
    allowed_planning_time: Annotated[float, Field(gt=0, le=86_400, allow_inf_nan=False)] | None = Field(
        None, description="seconds from submission after which the task ends failed with TIMED_OUT, whatever "
                          "stage it is in (MoveIt's allowed_planning_time); none: no limit but the service's own")
    max_velocity_scaling_factor: Fraction = Field(1.0, description="the fraction of every joint's velocity limit "
                                                                   "the plan's timing may use, in (0, 1]")
    max_acceleration_scaling_factor: Fraction = Field(1.0, description="the fraction of every joint's "
                                                                       "acceleration limit the timing may use")

    def spec_dict(self) -> dict[str, Any]:
        out = super().spec_dict()
        if (self.max_velocity_scaling_factor, self.max_acceleration_scaling_factor) != (1.0, 1.0):
            out["max_velocity_scaling_factor"] = self.max_velocity_scaling_factor
            out["max_acceleration_scaling_factor"] = self.max_acceleration_scaling_factor
        return out


Coordinate = Annotated[float, Field(allow_inf_nan=False, ge=-1e3, le=1e3)]
Rate = Annotated[float, Field(allow_inf_nan=False, ge=-1e5, le=1e5)]
Text = Annotated[str, Field(max_length=2000)]
Point3 = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]


class PointIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    t: Annotated[float, Field(allow_inf_nan=False, ge=0, le=1e4)]
    q: Annotated[list[Coordinate], Field(max_length=64)]
    qd: Annotated[list[Coordinate], Field(max_length=64)] | None = None
    qdd: Annotated[list[Rate], Field(max_length=64)] | None = None


class GraspEventIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    index: Annotated[int, Field(ge=0, le=MAX_POINTS)]
    agent: Name
    obj: Name
    grasp: bool


class TrajectoryIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    joint_names: Annotated[list[Name], Field(max_length=64)]
    points: Annotated[list[PointIn], Field(min_length=2, max_length=MAX_POINTS)]
    events: Annotated[list[GraspEventIn], Field(max_length=64)] = Field(default_factory=list)


class StepIn(BaseModel):
    """A step as GET /v1/tasks/{id} returns it: each robot's action text, waypoints and the joint trajectory."""

    model_config = ConfigDict(extra="forbid")
    actions: Annotated[dict[Name, Text], Field(max_length=16)]
    waypoints: Annotated[dict[Name, Annotated[list[Point3], Field(max_length=256)]], Field(max_length=16)] = Field(
        default_factory=dict)
    trajectory: TrajectoryIn | None


class PlanIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    steps: Annotated[list[StepIn], Field(max_length=MAX_STEPS)]


class ValidationCreate(SceneCreate):
    """A plan to check on a scene: given in full (`plan`, as GET /v1/tasks/{id} returns it), or a finished task's
    plan (`task_id`)."""

    plan: PlanIn | None = None
    task_id: Annotated[str, Field(min_length=1, max_length=64)] | None = None

    @model_validator(mode="after")
    def _one_plan(self) -> ValidationCreate:
        if (self.plan is None) == (self.task_id is None):
            raise ValueError("give exactly one of plan and task_id")
        return self


class ScenarioCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    family: FamilyName
    mode: Literal[(*SCENARIO_MODES, *SCENARIO_ALIASES)] = Field(  # type: ignore[valid-type]
        description="S1 random: the sampler; S2 similar: a sampled task similar to a cache-table task (alpha >= "
                    "tau or Pi holds); S3 dissimilar: a sampled task nothing cached is similar to; near: a cached "
                    "task with its objects moved a little (an easier variant, not the paper's)")
    seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0
    sampler: Literal[SAMPLERS] = Field(  # type: ignore[valid-type]
        SAMPLERS[0], description="mecobench: the paper's appendix scenes (the default); rocobench: RoCoBench's own "
                                 "layout, for a family whose scenes differ from MeCoBench's (else the same)")


