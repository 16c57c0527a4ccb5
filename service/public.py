"""What the API returns, and the task pose both ways: plain pydantic models with no simulator behind them, so
the SDK (clients/sdk.py) parses responses with the very models the service declares in its OpenAPI schema."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from sim.errors import CODE_MEANINGS, ErrorCode

# The names the API accepts, re-exported for clients (which reach the service over HTTP and import no sim/ module)
from sim.names import ABLATIONS as ABLATIONS
from sim.names import LLM_PLANNERS as LLM_PLANNERS
from sim.names import PAPER_ABLATIONS as PAPER_ABLATIONS
from sim.names import SCENARIO_ALIASES as SCENARIO_ALIASES
from sim.names import SCENARIO_MODES as SCENARIO_MODES
from sim.names import SOURCES, STATUSES
from sim.task import SAMPLERS

Status = Literal[STATUSES]  # type: ignore[valid-type]
# identical: a solved task's plan served as it is; s_planner: a similar task's plan adapted without the LLM;
# s_planner+llm: adapted, then the LLM continued from the step that broke; llm: planned by the LLM. "llm" names
# the planning module: a task whose planner is "expert" was planned by the family's expert there.
Source = Literal[SOURCES]  # type: ignore[valid-type]
LegacySource = Literal["cache", "s_planner", "llm", "s_planner+llm", "replay", "replay+llm"]
Finite = Annotated[float, Field(allow_inf_nan=False)]


class Pose(BaseModel):
    model_config = ConfigDict(extra="forbid")
    position: Annotated[list[Finite], Field(min_length=3, max_length=3, description="x, y, z in the world [m]")]
    yaw: Annotated[float, Field(allow_inf_nan=False, ge=-100, le=100, description="about z [rad]")] = 0.0


class JobAccepted(BaseModel):
    """A job (task, validation, scenario) written and sent to the workers: poll it by id."""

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
    qd: list[float] | None = Field(None, description="joint velocities [rad/s or m/s]; absent in a plan timed "
                                   "before 0.2, which is piecewise linear between its points")
    qdd: list[float] | None = Field(None, description="joint accelerations [rad/s^2 or m/s^2]")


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


class DurationPublic(BaseModel):
    """builtin_interfaces/Duration."""

    sec: int
    nanosec: int


class JointTrajectoryPointPublic(BaseModel):
    """trajectory_msgs/JointTrajectoryPoint (no effort)."""

    positions: list[float]
    velocities: list[float] = Field(description="empty for a plan timed before 0.2")
    accelerations: list[float] = Field(description="empty for a plan timed before 0.2")
    time_from_start: DurationPublic


class JointTrajectoryPublic(BaseModel):
    """trajectory_msgs/JointTrajectory, for one robot's controller: its own joint names."""

    joint_names: list[str]
    points: list[JointTrajectoryPointPublic]


class GraspTimePublic(BaseModel):
    time_from_start: DurationPublic
    obj: str
    grasp: bool = Field(description="true: the gripper closes on obj; false: it lets go")


# The FollowJointTrajectory tolerances every exported joint gets, one number for rad and (on a rail) m. Measured
# 2026-12-22 with clients/examples/controller.py (the robots' MJCF position servos with velocity feed-forward,
# 2 ms steps, no payload) on 18 tasks of all six families, 242 robot-steps: tracking error at most 8.7 mrad
# (UR5e), 6.0 (humanoid arm), 13.0 (Panda joint 3: kv 14 at kp 3500, the least damped), velocity error at most 0.26
# rad/s, every robot within GOAL_POSITION_TOL at most 0.21 s after its last point.
PATH_POSITION_TOL = 0.02  # 1.5x the worst error; as far as a step's start may be from the robot (sim/validate.py)
PATH_VELOCITY_TOL = 0.5  # about 2x the worst velocity error
GOAL_POSITION_TOL = 0.003  # where the twin counts a robot as arrived before it grasps (sim/execution.py HOLD_TOL)
GOAL_VELOCITY_TOL = 0.01  # a robot this slow has stopped; twice the twin's STEADY_SPEED
ACCELERATION_TOL = -1.0  # not checked: a position servo does not control it, and it jumps at each set point
GOAL_TIME_TOLERANCE_S = 0.5  # 2.4x the slowest arrival; the twin waits at most 1 s (sim/execution.py MAX_HOLD_S)
PATH_TOLERANCE_DOC = (f"one per joint: position {PATH_POSITION_TOL:g} rad (m), velocity {PATH_VELOCITY_TOL:g} rad/s "
                      f"(m/s), acceleration {ACCELERATION_TOL:g} (not checked), along the whole trajectory")
GOAL_TOLERANCE_DOC = (f"one per joint: position {GOAL_POSITION_TOL:g} rad (m), velocity {GOAL_VELOCITY_TOL:g} rad/s "
                      f"(m/s), acceleration {ACCELERATION_TOL:g} (not checked), at the last point")
GOAL_TIME_DOC = ("how long after the last point's time the joints may take to come within goal_tolerance: "
                 f"{GOAL_TIME_TOLERANCE_S:g} s")


class JointTolerancePublic(BaseModel):
    """control_msgs/JointTolerance: how far a joint may be from the trajectory (0: the controller's default; -1:
    not checked)."""

    name: str = Field(description="the joint, as its controller names it")
    position: float = Field(description="[rad, or m for a rail joint]")
    velocity: float = Field(description="[rad/s or m/s]")
    acceleration: float = Field(description="[rad/s^2 or m/s^2]")


class RobotTrajectoryPublic(BaseModel):
    """One robot's part of a step: a control_msgs/FollowJointTrajectory goal, and the grasps to make on the way."""

    robot: str
    action: str = Field(description="the robot's action in this step, e.g. PICK apple")
    joint_trajectory: JointTrajectoryPublic
    grasp_events: list[GraspTimePublic]
    path_tolerance: list[JointTolerancePublic] = Field(description=PATH_TOLERANCE_DOC)
    goal_tolerance: list[JointTolerancePublic] = Field(description=GOAL_TOLERANCE_DOC)
    goal_time_tolerance: DurationPublic = Field(description=GOAL_TIME_DOC)


class StepTrajectoriesPublic(BaseModel):
    step: int = Field(description="0-based; every robot's trajectory of a step starts and ends together")
    duration_s: float
    robots: list[RobotTrajectoryPublic]


class TrajectoriesPublic(BaseModel):
    """A task's plan per robot and step, in the shape ROS 2 joint trajectory controllers take."""

    task_id: str
    format: Literal["joint_trajectory"]
    steps: list[StepTrajectoriesPublic]


class MetricsPublic(BaseModel):
    planning_time_s: float
    search_time_s: float
    splanner_time_s: float
    llm_time_s: float = Field(description="the LLM's share of planning time, its modelled latency included")
    modelled_llm_time_s: float = Field(0.0, description="LLM latency the backend modelled rather than took "
                                       "(the offline stand-in's latency model), part of llm_time_s and "
                                       "planning_time_s")
    motion_planning_time_s: float
    sim_time_s: float = Field(description="physics of every step executed while planning (one run from the "
                                          "initial scene is the plan's validation), and the validator's checks")
    validation_time_s: float = Field(0.0, description="the validator's checks of the steps before their physics "
                                                      "(part of sim_time_s) [s]")
    reused_phases: int = Field(0, description="S-Planner: motions taken from the reference as they were")
    replanned_phases: int = Field(0, description="S-Planner: motions planned anew")
    llm_calls: int
    prompt_tokens: int
    completion_tokens: int


class CandidatePublic(BaseModel):
    id: str = Field(description="the cached task tested")
    score: float | None = Field(None, description="alpha (high overlap), the Pi score (low overlap), or alpha's "
                                "upper bound where the bound ruled the candidate out")
    similar: bool
    reason: str = Field(description='why: e.g. "region of blue_square differs", "alpha 0.620 below tau (0.85)"')


class AttemptPublic(BaseModel):
    id: str = Field(description="a similar reference the S-Planner tried")
    outcome: str


class SearchPublic(BaseModel):
    """What the task's search tested and why it chose as it did."""

    summary: str
    near_miss: bool = Field(description="a miss that nearly hit: one object in another region, or an alpha "
                            "within 0.1 of tau")
    tested: int = Field(description="candidates tested (a low-overlap miss tests none: its key found none)")
    skipped: int = Field(0, description="candidates the alpha bound ruled out without replaying them")
    candidates: list[CandidatePublic] = Field(description="the best ten, with scores and reasons; for a "
                                              "low-overlap miss, the nearest cache-table tasks and why they differ")
    used: str | None = Field(None, description="the reference the plan came from")
    attempts: list[AttemptPublic] = Field(default_factory=list, description="references the S-Planner tried, "
                                          "in order, and why the next was tried")


class ErrorPublic(BaseModel):
    """Why a job failed: a code to branch on, and what happened."""

    code: ErrorCode = Field(description="; ".join(f"{c.value}: {CODE_MEANINGS[c]}" for c in ErrorCode))
    message: str

    @classmethod
    def of(cls, message: str | None, code: str | None) -> ErrorPublic | None:
        """A stored failure; a message stored without a code (none should be) is an INTERNAL_ERROR."""
        return cls(code=ErrorCode(code) if code else ErrorCode.INTERNAL_ERROR, message=message) if message else None


class TaskPublic(BaseModel):
    id: str
    status: Status
    tenant: str = Field("default", description="whose task it is: its cache is the tenant's")
    family: str
    planner: str
    memoize: bool
    search_cache: bool = True
    admit: bool = True
    ablation: str | None = Field(None, description="the MeCo mechanism the task was planned without, if any")
    spec: dict[str, Any]
    source: Source | None = None
    legacy_source: LegacySource | None = Field(
        None, deprecated=True, description="deprecated, removed in 0.3: the 0.1 value of source, where cache meant "
                                           "both identical and an S-Planner plan that reused every motion")
    settled: dict[str, float] = Field(default_factory=dict, description="objects that settling moved from their "
                                      "submitted pose, and how far [m]: the plan is for the settled scene")
    reference_task: str | None = None
    similarity: float | None = None
    admitted: bool | None = None
    admission: str | None = Field(None, description='why the task was or was not admitted to the cache, e.g. '
                                  '"effective step count S=5 > S_base=4"')
    seed: int = Field(0, description="the seed the task's random choices were made from")
    plan: PlanPublic | None = None
    metrics: MetricsPublic | None = None
    search: SearchPublic | None = Field(None, description="the cache search of a memoized task")
    error: ErrorPublic | None = Field(None, description="a failed task's error code and message")
    attempt: int = 0
    created_at: float
    finished_at: float | None = None


class ValidationReason(BaseModel):
    step: int = Field(description="1-based step of the plan; 0: the scene itself")
    kind: str = Field(description="rule, start, limits, collision, grasp, physics, scene, parse")
    robot: str | None = None
    object: str | None = None
    where: str
    message: str


class ValidationPublic(BaseModel):
    """A plan checked as it is on a scene: it may run (valid) and it completes the task (success)."""

    id: str
    status: Status
    family: str
    spec: dict[str, Any]
    valid: bool | None = None
    success: bool | None = None
    steps_checked: int | None = None
    reasons: list[ValidationReason] = Field(default_factory=list)
    unmet: list[str] = Field(default_factory=list, description="a valid plan that does not complete the task: what "
                             "the family's success rule finds wrong after its last step, object by object")
    sim_time_s: float | None = None
    error: ErrorPublic | None = None
    created_at: float
    finished_at: float | None = None


class TaskSpecPublic(BaseModel):
    """A task ready to POST to /v1/tasks."""

    family: str
    objects: dict[str, Pose]
    obstacles: dict[str, Pose] = Field(default_factory=dict)
    constraints: list[str] = Field(default_factory=list)


class ScenarioSimilarity(BaseModel):
    reference: str | None = Field(None, description="the best similar cached task (S2, near), or the nearest "
                                  "one tested (S3)")
    score: float | None = Field(None, description="its alpha (high overlap) or Pi score (low overlap)")
    verdict: str = Field("", description='e.g. "alpha 0.912 reusable (0.85)", "every object stays in its region"')
    draws: int = Field(1, description="sampled scenes tried before one qualified")


class ScenarioPublic(BaseModel):
    """A MeCoBench scenario task, made by a worker against the live cache (it runs physics and similarity)."""

    id: str
    status: Status
    family: str
    mode: str
    seed: int
    sampler: str = Field(SAMPLERS[0], description="the family's scene sampler the task was drawn from")
    task: TaskSpecPublic | None = Field(None, description="the task, ready to POST to /v1/tasks")
    similarity: ScenarioSimilarity | None = Field(None, description="what similarity testing said of the task "
                                                  "against the cache table when it was made")
    error: ErrorPublic | None = None
    created_at: float
    finished_at: float | None = None


class Percentiles(BaseModel):
    count: int
    p50: float | None
    p95: float | None
    exact: bool = Field(default=False, description="the times themselves (one task), not read from histogram buckets")


class FamilyStats(BaseModel):
    entries: int = Field(description="tasks in the cache table (at most k)")
    k: int
    global_table: int = Field(description="every admitted task, with its frequency")
    stale: int = Field(0, description="entries validated by another twin (robot models, limits, family version, "
                                      "validator): not served until `meco cache revalidate` checks them")
    frequency_sum: int
    hits: int = Field(description="tasks that succeeded with a cache-table reference")
    global_hits: int = Field(description="cache-table misses credited to a similar task further down the global table")
    misses: int
    failed_reuses: int = Field(0, description="tasks that found a reference and failed nonetheless (no hit)")
    near_misses: int = Field(0, description="misses whose search found a candidate that came close (the search "
                                            "record's near_miss)")
    hit_rate: float | None = Field(description="hits / (hits + misses + failed reuses)")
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
    pinned: bool = False


class CacheStats(BaseModel):
    tenant: str | None = Field(default=None, description="whose numbers these are (the key's tenant; no key: the "
                                                         "default tenant's); none for an operator's key, which sums "
                                                         "every tenant")
    families: dict[str, FamilyStats]
    top_entries: dict[str, list[TopEntry]] = Field(description="per family the most used entries; empty without a "
                                                               "key (a viewer, submit or admin key)")


class EntryPublic(BaseModel):
    id: str
    tenant: str = Field(description="whose cache it is in (an operator sees every tenant's)")
    family: str
    signature: str
    steps: int
    frequency: int
    created_at: float
    last_used_at: float | None
    job_id: str | None
    in_cache_table: bool
    pinned: bool = Field(False, description="an operator pinned it: in the cache table whatever its frequency")
    spec: dict[str, Any]


class EntryDetail(EntryPublic):
    plan: PlanPublic


class PhaseMarkPublic(BaseModel):
    end: Annotated[int, Field(ge=0, description="the trajectory point where the motion phase ends")]
    goals: dict[str, list[float]] = Field(description="each robot's end-effector goal of the phase: x, y, z and "
                                                      "its orientation as a quaternion")


class ExportedEntry(BaseModel):
    """One cache entry as the exchange format carries it (worker/storage/exchange.py)."""

    model_config = ConfigDict(extra="forbid")
    id: Annotated[str, Field(min_length=1, max_length=64)]
    spec: dict[str, Any] = Field(description="the task, as GET /v1/tasks/{id} returns it")
    plan: PlanPublic
    phases: list[list[PhaseMarkPublic]] = Field(
        default_factory=list, description="per step, where each motion phase of its trajectory ends and each "
        "robot's goal there: what the S-Planner and the search reuse a plan by (a controller's plan has none). An "
        "entry without them imports, but the search can measure no reusable path on it")
    frequency: Annotated[int, Field(ge=0, le=2**31 - 1)] = 0
    pinned: bool = False
    checksum: str = Field(description="sha256 of the entry's other fields as canonical JSON (sorted keys, no "
                                      "spaces): an entry changed after export is refused")


class CacheExport(BaseModel):
    """A family's cache entries, to import into another service: `meco cache export` / `import`."""

    model_config = ConfigDict(extra="forbid")
    format: Literal["meco-cache"] = "meco-cache"
    version: Literal[1] = 1
    family: str
    exported_at: float
    entries: Annotated[list[ExportedEntry], Field(max_length=10_000)]


class RefusedEntry(BaseModel):
    id: str
    reason: str


class RevalidationPublic(BaseModel):
    """A family's stale entries re-validated in the running twin: those that pass kept, the others removed."""

    id: str
    status: Status
    family: str
    stale: int = Field(0, description="stale entries when it started")
    checked: int = 0
    kept: list[str] = Field(default_factory=list)
    removed: list[RefusedEntry] = Field(default_factory=list, description="each with why its plan failed")
    error: ErrorPublic | None = None
    created_at: float
    finished_at: float | None = None


class ImportPublic(BaseModel):
    """An import: every entry checked (its checksum, its plan re-validated in the running twin), the ones that
    pass added with their frequency and pin, the others refused with why."""

    id: str
    status: Status
    family: str
    entries: int = Field(description="entries in the document")
    checked: int = Field(0, description="entries checked so far")
    imported: list[str] = Field(default_factory=list, description="the ids the imported entries have here")
    refused: list[RefusedEntry] = Field(default_factory=list)
    error: ErrorPublic | None = None
    created_at: float
    finished_at: float | None = None


class EntriesPublic(BaseModel):
    data: list[EntryPublic]
    count: int


class Message(BaseModel):
    detail: str


class Health(BaseModel):
    status: Literal["ok", "unavailable"]
    checks: dict[str, str] = Field(default_factory=dict)


class Info(BaseModel):
    """What a benchmark report names: the service's version, LLM backend, storage and queue, k per family."""

    version: str
    llm_backend: str
    database: str
    queue: str
    k: dict[str, int]
    extensions: dict[str, float] = Field(default_factory=dict, description="our mechanisms beyond the paper's "
                                         "MeCo and their settings (0: off): more_references (further similar "
                                         "references tried after an S-Planner failure), lfu_aging_hits")
    knobs: dict[str, dict[str, float | None]] = Field(default_factory=dict, description="per family, what a report "
                                                      "names: the MeCo parameters tau (None: the family tests Pi), "
                                                      "eps and eta, and the offline stand-in's error model "
                                                      "(standin_error_rate, standin_fix_rate, standin_poor_rate, "
                                                      "standin_silent_rate)")
