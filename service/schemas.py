"""What the API takes and returns. Requests are checked here, down to every number and name, so nothing
malformed reaches a worker; a failed check is a 422 whose message names the field."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from sim.families import ALL, load

FamilyName = Literal[tuple(sorted(ALL))]  # type: ignore[valid-type]
PlannerName = Literal["central", "roco"]
Status = Literal["queued", "running", "succeeded", "failed"]
Source = Literal["cache", "s_planner", "llm", "s_planner+llm"]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Name = Annotated[str, Field(min_length=1, max_length=64)]
MAX_OBJECTS = 32


class Pose(BaseModel):
    model_config = ConfigDict(extra="forbid")
    position: Annotated[list[Finite], Field(min_length=3, max_length=3, description="x, y, z in the world [m]")]
    yaw: Annotated[float, Field(allow_inf_nan=False, ge=-100, le=100, description="about z [rad]")] = 0.0


def _check_poses(field: str, poses: dict[str, Pose], known: tuple[str, ...], lo: tuple, hi: tuple,
                 require_all: bool) -> None:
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


class TaskCreate(BaseModel):
    """A task: either a seeded scene of the family, or every object's pose."""

    model_config = ConfigDict(extra="forbid")
    family: FamilyName
    scene_seed: Annotated[int, Field(ge=0, le=2**31 - 1)] | None = None
    objects: Annotated[dict[Name, Pose], Field(max_length=MAX_OBJECTS)] | None = None
    obstacles: Annotated[dict[Name, Pose], Field(max_length=MAX_OBJECTS)] = Field(default_factory=dict)
    constraints: Annotated[list[Annotated[str, Field(max_length=128)]], Field(max_length=16)] = Field(
        default_factory=list)
    planner: PlannerName = "central"
    memoize: bool = Field(True, description="false: plain LLM planning, the cache is neither read nor written")

    @model_validator(mode="after")
    def _fits_family(self) -> TaskCreate:
        fam = load(self.family)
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
        return self

    def spec_dict(self) -> dict[str, Any]:
        """The TaskSpec (sim.task) as a dict, with the seeded scene's objects filled in."""
        if self.objects is None:
            return load(self.family).sample(self.scene_seed).to_dict()
        out: dict[str, Any] = {"family": self.family, "objects": {
            n: {"position": p.position, "yaw": p.yaw % (2 * math.pi)} for n, p in self.objects.items()}}
        if self.obstacles:
            out["obstacles"] = {n: {"position": p.position, "yaw": p.yaw} for n, p in self.obstacles.items()}
        if self.constraints:
            out["constraints"] = list(self.constraints)
        return out


class TaskAccepted(BaseModel):
    id: str
    status: Status


class GraspEventPublic(BaseModel):
    index: int = Field(description="the trajectory point at which the grasp or release happens")
    agent: str
    obj: str
    grasp: bool


class PointPublic(BaseModel):
    t: float = Field(description="time from the start of the step [s]")
    q: list[float] = Field(description="joint positions in the order of joint_names [rad or m]")


class TrajectoryPublic(BaseModel):
    joint_names: list[str]
    points: list[PointPublic]
    events: list[GraspEventPublic] = Field(default_factory=list)


class StepPublic(BaseModel):
    actions: dict[str, str] = Field(description="each robot's high-level action, e.g. PICK apple")
    waypoints: dict[str, list[list[float]]] = Field(description="each robot's end-effector path points [m]")
    trajectory: TrajectoryPublic | None


class PlanPublic(BaseModel):
    steps: list[StepPublic]


class MetricsPublic(BaseModel):
    planning_time_s: float
    search_time_s: float
    splanner_time_s: float
    llm_time_s: float
    motion_planning_time_s: float
    sim_time_s: float
    llm_calls: int
    prompt_tokens: int
    completion_tokens: int


class TaskPublic(BaseModel):
    id: str
    status: Status
    family: str
    planner: str
    memoize: bool
    spec: dict[str, Any]
    source: Source | None = None
    reference_task: str | None = None
    similarity: float | None = None
    admitted: bool | None = None
    plan: PlanPublic | None = None
    metrics: MetricsPublic | None = None
    error: str | None = None
    attempt: int = 0
    created_at: float
    finished_at: float | None = None


class ScenarioCreate(BaseModel):
    model_config = ConfigDict(extra="forbid")
    family: FamilyName
    mode: Literal["random", "similar", "dissimilar"]
    seed: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0


class TaskSpecPublic(BaseModel):
    """A task ready to POST to /v1/tasks."""

    family: str
    objects: dict[str, Pose]
    obstacles: dict[str, Pose] = Field(default_factory=dict)
    constraints: list[str] = Field(default_factory=list)


class Percentiles(BaseModel):
    count: int
    p50: float | None
    p95: float | None


class FamilyStats(BaseModel):
    entries: int = Field(description="tasks in the cache table (at most k)")
    k: int
    global_table: int = Field(description="every admitted task, with its frequency")
    frequency_sum: int
    hits: int = Field(description="tasks served from a cache-table reference")
    global_hits: int = Field(description="cache-table misses credited to a similar task further down the global table")
    misses: int
    hit_rate: float | None
    jobs: dict[str, int]
    llm_calls: int
    prompt_tokens: int
    completion_tokens: int
    tokens_saved_estimate: int = Field(description="hits x the mean tokens of an LLM-planned task of the family")
    time_saved_estimate_s: float
    planning_time_s: dict[str, Percentiles] = Field(description="by source")


class TopEntry(BaseModel):
    id: str
    frequency: int
    steps: int


class CacheStats(BaseModel):
    families: dict[str, FamilyStats]
    top_entries: dict[str, list[TopEntry]]


class EntryPublic(BaseModel):
    id: str
    family: str
    signature: str
    steps: int
    frequency: int
    created_at: float
    last_used_at: float | None
    job_id: str | None
    in_cache_table: bool
    spec: dict[str, Any]


class EntryDetail(EntryPublic):
    plan: PlanPublic


class EntriesPublic(BaseModel):
    data: list[EntryPublic]
    count: int


class Message(BaseModel):
    detail: str


class Health(BaseModel):
    status: Literal["ok", "unavailable"]
    checks: dict[str, str] = Field(default_factory=dict)
