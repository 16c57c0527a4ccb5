"""Similarity testing (paper, section 3.2): the point mapping Pi for low-overlap families, the reuse ratio
alpha (back checking, then collision checking of the reference path replayed in the current twin) for
high-overlap ones, and alpha's upper bound, on the traces of reference paths a worker keeps (`traces.py`);
`ranking.py` searches the candidates with them."""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from sim.collision import CollisionChecker, Held
from sim.families.family import Family
from sim.families.subtasks import Subtask
from sim.geometry import quat_from_yaw, relative_pose
from sim.plan import Step
from sim.runner import Cell
from sim.state import SceneState
from sim.task import ObjectPose, TaskSpec
from worker.engine.task_model import CachedTask
from worker.engine.traces import Measured, Trace, TraceCache, bound_alphas, trace_of, trajectory_of


@dataclass(frozen=True)
class Similarity:
    similar: bool
    score: float  # alpha (high overlap) or 1 / (1 + mean displacement in metres) (low overlap)
    reason: str
    alphas: tuple[float, ...] = ()  # per subtask (high overlap)


@dataclass(frozen=True)
class Match:
    task: CachedTask
    similarity: Similarity


def moved_by(a: ObjectPose, b: ObjectPose) -> float:
    """Distance [m] plus 0.1 m per radian of yaw change between two poses."""
    dyaw = abs((a.yaw - b.yaw + math.pi) % (2 * math.pi) - math.pi)
    return math.dist(a.position, b.position) + 0.1 * dyaw


def displacement(ref: TaskSpec, cur: TaskSpec) -> float:
    """Mean object displacement [m] plus 0.1 m per radian of yaw change: the 'least pose change'."""
    total = sum(moved_by(p, ref.objects[name]) for name, p in cur.objects.items())
    return total / max(1, len(cur.objects))


def _obstacles_differ(family: Family, ref: TaskSpec, cur: TaskSpec) -> str | None:
    """Obstacles are part of the context: both tasks must place the same ones, each within the family's
    tolerance (or, if the family says so, in the same region)."""
    if set(ref.obstacles) != set(cur.obstacles):
        return "different obstacles"
    for name, p in sorted(cur.obstacles.items()):
        r = ref.obstacles[name]
        a, b = family.obstacle_region(name, r), family.obstacle_region(name, p)
        if a is not None or b is not None:
            if a != b:
                return f"obstacle {name} moved from {a} to {b}"
        elif moved_by(p, r) > family.obstacle_tolerance:
            return f"obstacle {name} moved by {moved_by(p, r):.3f} m"
    return None


def same_context(family: Family, ref: TaskSpec, cur: TaskSpec) -> str | None:
    if ref.family != cur.family:
        return f"another family ({ref.family})"
    if tuple(ref.constraints) != tuple(cur.constraints):
        return "different task constraints"
    if set(ref.objects) != set(cur.objects):
        return "different objects"
    return _obstacles_differ(family, ref, cur)


def point_mapping(family: Family, ref: TaskSpec, cur: TaskSpec) -> Similarity:
    """Pi exists iff every object lies in the same region in both tasks (and C, R, D, S agree, obstacles
    included)."""
    why = same_context(family, ref, cur)
    if why:
        return Similarity(False, 0.0, why)
    for name, p in sorted(cur.objects.items()):
        a, b = family.region_of(name, ref.objects[name].position), family.region_of(name, p.position)
        if a != b:
            return Similarity(False, 0.0, f"{name} moved from {a} to {b}")
    return Similarity(True, 1.0 / (1.0 + displacement(ref, cur)), "every object stays in its region")


def back_check(x: np.ndarray, x_c: float, pick: bool) -> np.ndarray:
    """Which points of a reference path survive back checking. d is the path's direction along x. A PICK
    keeps the part before the current target (no overshoot: d (x_c - x_s) >= 0); a PLACE keeps the part
    after the current start (no backtracking: d (x_s - x_c) >= 0)."""
    d = 1.0 if x[-1] >= x[0] else -1.0
    return d * (x_c - x) >= -1e-9 if pick else d * (x - x_c) >= -1e-9


def horizontal_length(points: np.ndarray) -> float:
    if len(points) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(points[:, :2], axis=0), axis=1)))


@dataclass
class Segment:
    """A reference step's main phase replayed in the current twin."""

    q: np.ndarray  # (N, n) reference configurations at even end-effector spacing
    ee: dict[str, np.ndarray]  # agent -> (N, 3) end-effector positions
    kept: dict[str, np.ndarray]  # agent -> indices surviving back checking, in order
    first_collision: dict[str, int | None]  # agent -> its first colliding configuration among `kept`
    goal_distance: dict[str, float] = field(default_factory=dict)  # agent -> delta x goal
    arc: dict[str, np.ndarray] = field(default_factory=dict)  # agent -> horizontal length travelled to each point

    def valid(self, agent: str) -> np.ndarray:
        """The agent's reusable indices: back-checked, cut before the first collision among them (paper, section
        3.3: collision checking runs on the back-checked part R_b)."""
        k, first = self.kept[agent], self.first_collision.get(agent)
        return k if first is None else k[k < first]

    def alpha(self, agent: str) -> float:
        return path_alpha(self.ee[agent], self.valid(agent), self.goal_distance[agent], self.arc.get(agent))


def path_alpha(ee: np.ndarray, k: np.ndarray, goal: float, arc: np.ndarray | None) -> float:
    """One subtask's alpha: the horizontal length of its reusable points `k` over its goal distance."""
    if goal < 1e-3:
        return 1.0
    if len(k) < 2:
        return 0.0
    if arc is not None and k[-1] - k[0] + 1 == len(k):  # a run of points: its length is a difference
        length = float(arc[k[-1]] - arc[k[0]])
    else:
        length = horizontal_length(ee[k])
    return min(1.0, max(0.0, length / goal))


def grasping_of(targets: dict[str, Subtask]) -> dict[str, set[str]]:
    """What each robot may touch because its measured phase ends in grasping it."""
    return {a: {t.obj} for a, t in targets.items() if t.grasps}


def replay(checker: CollisionChecker, ref_step: Step, targets: dict[str, Subtask], held: dict[str, Held],
           trace: Trace | None = None, stride: int = 1) -> Segment:
    """Replay the main phase of `ref_step` in the checker's current world, measuring each robot's subtask in
    `targets`. The path is resampled to even end-effector spacing, so that index steps are even steps in space.
    Each robot's path is back-checked, then collision-checked on what back checking kept, and cut before its
    first collision there. stride > 1 checks every stride-th of those points only: its segment bounds the real
    one from above (a collision only cuts valid points off, and the first one found among every stride-th point
    is no earlier than the true first); probe checks each carried path's first point alone, bound_alphas none."""
    trace = trace or trace_of(checker, ref_step)
    idx = trace.even(tuple(targets))
    q = trace.fine[idx]
    ee = trace.even_ee(tuple(targets))
    allowed = checker.allowed(held, grasping_of(targets))
    kept, goal, member = {}, {}, {}
    for a, t in targets.items():
        kept[a] = np.flatnonzero(back_check(ee[a][:, 0], t.x_c, t.reaching))
        member[a] = np.zeros(len(q), dtype=bool)
        member[a][kept[a]] = True
        start = ee[a][0, :2] if t.start_xy is None else t.start_xy
        goal[a] = float(np.linalg.norm(t.goal_xy - start))
    first: dict[str, int | None] = dict.fromkeys(targets)
    waiting = {a for a in targets if len(kept[a])}
    union = np.unique(np.concatenate([kept[a] for a in waiting])) if waiting else np.zeros(0, dtype=int)
    for i in union[::stride]:
        if not checker.is_free(q[i], allowed, 0.0, held):
            for a in [a for a in waiting if member[a][i]]:
                first[a] = int(i)
                waiting.discard(a)
            if not waiting:
                break
    return Segment(q, ee, kept, first, goal, trace.arcs(tuple(targets)))


def _pick_pose_in_tcp(checker: CollisionChecker, agent: str, ref: CachedTask, step_index: int, obj: str) -> Held:
    """How the reference held `obj`: its initial pose in the tcp frame where the robot stood once it held it
    (the next step starts there, as physics left it; the PICK's planned end, for a last step) (a body no task
    places, a hinged door, is taken where it is now)."""
    steps = ref.plan.steps
    nxt = steps[step_index + 1].trajectory if step_index + 1 < len(steps) else None
    traj = trajectory_of(steps[step_index])
    q_grasp = nxt.q[0] if nxt is not None else traj.q[traj.phase_slices()[0]][-1]
    checker.set_configuration(q_grasp, {})
    if obj not in ref.spec.objects:
        return checker.hold(agent, obj)
    tcp = checker.twin.robots[agent].tcp_body
    pose = ref.spec.objects[obj]
    p, q = relative_pose(checker.data.xpos[tcp], checker.data.xquat[tcp], pose.position, quat_from_yaw(pose.yaw))
    return Held(obj, p, q)


def upper_bounds(cell: Cell, refs: list[CachedTask], traces: TraceCache, state: SceneState) -> list[Similarity]:
    """alpha's upper bound for each reference (each in the context of the task the twin holds, in `state`):
    collisions left out, the measured paths of every reference bounded in one pass (bound_alphas)."""
    family, checker = cell.family, cell.checker
    computed = traces.computed
    names = tuple(sorted(state.objects))
    tables = [traces.measured(checker, family, ref, names) for ref in refs]
    if traces.computed != computed:  # a new trace moved the checker's robots
        checker.sync()
    xy = np.array([state.objects[o].position[:2] for o in names]).reshape(-1, 2)
    flat = bound_alphas(Measured.join(tables), xy).tolist()
    counts = [len(t.obj) for t in tables]
    out, i = [], 0
    for n in counts:
        alphas, i = tuple(flat[i:i + n]), i + n
        if not alphas:
            out.append(Similarity(False, 0.0, "the reference has no subtask to reuse"))
            continue
        most = sum(alphas) / len(alphas)
        out.append(Similarity(False, most, f"alpha at most {most:.3f} (collisions left out)", alphas))
    return out


def _walk(cell: Cell, ref: CachedTask, state: SceneState) -> Iterator[tuple[int, Step, dict[str, Subtask],
                                                                          dict[str, Held]]]:
    """The reference's measured steps in order, each with its subtasks on `state` and what the robots hold,
    the checker's world advanced to it: objects the reference has already packed are taken out of the way,
    objects it carries are carried as it held them. Who holds what after a step is the family's to say. The
    caller syncs the checker before and after."""
    family, checker = cell.family, cell.checker
    held: dict[str, Held] = dict(checker.held)  # tools a robot holds from the start
    for j, step in enumerate(ref.plan.steps):
        targets = family.subtasks(step, state)
        if not targets:
            continue
        yield j, step, targets, held
        after = family.held_after(step, {a: h.obj for a, h in held.items()})
        for a, t in targets.items():
            obj = after.get(a)
            if obj is None:
                held.pop(a, None)
                checker.park(t.obj)
            elif a not in held or held[a].obj != obj:
                held[a] = _pick_pose_in_tcp(checker, a, ref, j, obj)


def probe(cell: Cell, ref: CachedTask, traces: TraceCache, state: SceneState, bound: Similarity,
          floor: float) -> Similarity:
    """alpha's upper bound `bound` tightened by one collision check per carried path, at its first
    back-checked point: a carried object that starts out in another one leaves its subtask nothing to reuse.
    It is what rules most candidates out, at a fraction of a replay, stopping as soon as alpha can no longer
    reach `floor`."""
    checker = cell.checker
    alphas, n = list(bound.alphas), len(bound.alphas)
    if n == 0:
        return bound
    i = 0
    checker.sync()
    try:
        for j, _, targets, held in _walk(cell, ref, state):
            carried = [(i + k, a, t) for k, (a, t) in enumerate(targets.items()) if not t.reaching]
            i += len(targets)
            if not carried:
                continue
            trace = traces.get(checker, ref, j)
            agents = tuple(targets)
            even, ee = trace.even(agents), trace.even_ee(agents)
            allowed = checker.allowed(held, grasping_of(targets))
            for k, a, t in carried:
                kept = back_check(ee[a][:, 0], t.x_c, False)
                if kept.any() and not checker.is_free(trace.fine[even[int(np.argmax(kept))]], allowed, 0.0, held):
                    alphas[k] = 0.0
            most = sum(alphas) / n
            if most < floor:
                return Similarity(False, most, f"alpha at most {most:.3f} after step {j + 1}, below {floor:.3f}")
    finally:
        checker.sync()
    most = sum(alphas) / n
    return Similarity(False, most, f"alpha at most {most:.3f} (collisions at each carried path's first point)",
                      tuple(alphas))


def reuse_ratio(cell: Cell, ref: CachedTask, cur: TaskSpec, traces: TraceCache | None = None,
                floor: float = 0.0, bounds: tuple[float, ...] = (),
                state: SceneState | None = None, stride: int = 1) -> Similarity:
    """alpha = mean over the reference's subtasks of reusable horizontal length / goal distance, with the
    reference's joint paths replayed in the current scene (the twin must hold `cur`), as _walk sets it out
    (upper_bounds and probe bound it for less). Given the per-subtask `bounds`, the replay stops as soon as
    alpha can no longer reach `floor`; stride > 1 checks collisions at every stride-th point only, for a
    tighter bound at a fraction of the cost. `state` is the twin's (a search of many candidates reads it
    once)."""
    why = same_context(cell.family, ref.spec, cur)
    if why:
        return Similarity(False, 0.0, why)
    traces = traces or TraceCache()
    checker = cell.checker
    checker.sync()
    state = state or cell.twin.state()
    alphas: list[float] = []
    try:
        for j, step, targets, held in _walk(cell, ref, state):
            seg = replay(checker, step, targets, held, traces.get(checker, ref, j), stride)
            alphas += [seg.alpha(a) for a in targets]
            if len(bounds) > len(alphas):
                most = (sum(alphas) + sum(bounds[len(alphas):])) / len(bounds)
                if most < floor:
                    return Similarity(False, most, f"alpha at most {most:.3f} after step {j + 1}, below {floor:.3f}")
    finally:
        checker.sync()
    if not alphas:
        return Similarity(False, 0.0, "the reference has no subtask to reuse")
    alpha = sum(alphas) / len(alphas)
    tau = cell.family.memo.tau or 1.0
    if stride > 1:
        return Similarity(False, alpha, f"alpha at most {alpha:.3f} (collisions every {stride}th point)", tuple(alphas))
    verdict = "reusable" if alpha >= tau else "below tau"
    return Similarity(alpha >= tau, alpha, f"alpha {alpha:.3f} {verdict} ({tau})", tuple(alphas))
