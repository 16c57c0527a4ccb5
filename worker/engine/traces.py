"""Traces of cached reference paths, which a worker computes once per reference step and keeps, and alpha's
upper bound on them: back checking alone, for every candidate of a search in one numpy pass."""

from __future__ import annotations

import weakref
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from sim.collision import CollisionChecker
from sim.families.family import Family
from sim.motion import densify
from sim.plan import Plan, Step, Trajectory
from worker.engine.task_model import CachedTask

FINE_STEP = 0.01  # [rad] joint resolution at which a reference path is traced
REPLAY_SPACING = 0.02  # [m] end-effector spacing of the replayed points
TRACE_CACHE = 4096  # reference steps whose traces a worker keeps
MEASURED = 1024  # references whose measures a worker keeps, for the bound


@dataclass(frozen=True)
class Trace:
    """A reference step's main phase at fine joint resolution with every robot's end-effector path. It
    depends on the reference alone, so a worker computes it once per cached step (see TraceCache)."""

    fine: np.ndarray  # (M, n)
    ee: dict[str, np.ndarray]  # agent -> (M, 3)
    _even: dict[tuple[str, ...], np.ndarray] = field(default_factory=dict, compare=False)
    _arcs: dict[tuple[str, ...], dict[str, np.ndarray]] = field(default_factory=dict, compare=False)
    _even_ee: dict[tuple[str, ...], dict[str, np.ndarray]] = field(default_factory=dict, compare=False)

    def arcs(self, agents: tuple[str, ...]) -> dict[str, np.ndarray]:
        """Per agent, the horizontal length of its end-effector path up to each point of `even(agents)`."""
        if agents not in self._arcs:
            idx = self.even(agents)
            self._arcs[agents] = {a: np.concatenate([[0.0], np.cumsum(np.linalg.norm(
                np.diff(self.ee[a][idx, :2], axis=0), axis=1))]) for a in agents}
        return self._arcs[agents]

    def even_ee(self, agents: tuple[str, ...]) -> dict[str, np.ndarray]:
        """Per agent, its end-effector positions at the points of `even(agents)`."""
        if agents not in self._even_ee:
            idx = self.even(agents)
            self._even_ee[agents] = {a: self.ee[a][idx] for a in agents}
        return self._even_ee[agents]

    def even(self, agents: tuple[str, ...]) -> np.ndarray:
        """Indices of the fine path at even spacing of the agents' summed end-effector travel."""
        if agents not in self._even:
            travel = np.zeros(len(self.fine))
            for a in agents:
                travel[1:] += np.linalg.norm(np.diff(self.ee[a], axis=0), axis=1)
            arc = np.cumsum(travel)
            samples = np.linspace(0.0, arc[-1], max(2, int(arc[-1] / REPLAY_SPACING) + 1))
            self._even[agents] = np.unique(np.minimum(np.searchsorted(arc, samples), len(self.fine) - 1))
        return self._even[agents]


def trajectory_of(step: Step) -> Trajectory:
    """A cached step's trajectory: every step the cache holds was planned (an AttributeError, as reading from its
    None would be, if not)."""
    if step.trajectory is None:
        raise AttributeError("the cached step has no trajectory")
    return step.trajectory


def trace_of(checker: CollisionChecker, ref_step: Step) -> Trace:
    traj = trajectory_of(ref_step)
    fine = densify(traj.q[traj.phase_slices()[0]], FINE_STEP)
    sites = {a: r.ee_site for a, r in checker.twin.robots.items()}
    ee = {a: np.empty((len(fine), 3)) for a in sites}
    for i, config in enumerate(fine):
        checker.set_configuration(config, {})
        for a, site in sites.items():
            ee[a][i] = checker.data.site_xpos[site]
    return Trace(fine, ee)


@dataclass(frozen=True)
class PathSet:
    """End-effector paths at even spacing end to end, as back checking and the bound need them: the measured
    paths of a reference's steps, or of a whole cache table's, so that one numpy pass bounds them all."""

    x: np.ndarray  # (P,) x of every point
    arc: np.ndarray  # (P,) horizontal length travelled along its own path up to each point
    start: np.ndarray  # (n, 2) each path's first point (x, y)
    lens: np.ndarray  # (n,) points of each path, in order

    @staticmethod
    def join(sets: list[PathSet]) -> PathSet:
        if not sets:
            return PathSet(np.zeros(0), np.zeros(0), np.zeros((0, 2)), np.zeros(0, dtype=int))
        return PathSet(*(np.concatenate([getattr(p, f) for p in sets]) for f in ("x", "arc", "start", "lens")))


@dataclass(frozen=True)
class Measured:
    """A reference's (or a cache table's) measures, one per path: the object each measures (an index into
    the scene's sorted object names), whether it reaches for it, and a carried object's goal (x, y)."""

    paths: PathSet
    obj: np.ndarray  # (n,)
    reaching: np.ndarray  # (n,) bool
    goal: np.ndarray  # (n, 2), NaN where reaching

    @staticmethod
    def join(tables: list[Measured]) -> Measured:
        if not tables:
            return Measured(PathSet.join([]), np.zeros(0, dtype=int), np.zeros(0, dtype=bool), np.zeros((0, 2)))
        return Measured(PathSet.join([t.paths for t in tables]), *(np.concatenate([getattr(t, f) for t in tables])
                                                                   for f in ("obj", "reaching", "goal")))


class TraceCache:
    """Traces of cached reference steps by (task id, step index), least recently used dropped first. An
    entry's plan never changes, so a trace never goes stale."""

    def __init__(self, size: int = TRACE_CACHE) -> None:
        self.size = size
        self._traces: OrderedDict[tuple, Trace] = OrderedDict()
        self._measured: OrderedDict[tuple[int, tuple[str, ...]], tuple[weakref.ref[Plan], Measured]] = OrderedDict()
        self.computed = 0  # traces computed (each moved the checker's robots)

    def get(self, checker: CollisionChecker, ref: CachedTask, j: int) -> Trace:
        q = trajectory_of(ref.plan.steps[j]).q
        key = (ref.id, j, q.shape, float(q.sum()))  # an id reused for another plan (tests do) is another key
        if key in self._traces:
            self._traces.move_to_end(key)
            return self._traces[key]
        trace = self._traces[key] = trace_of(checker, ref.plan.steps[j])
        self.computed += 1
        if len(self._traces) > self.size:
            self._traces.popitem(last=False)
        return trace

    def measured(self, checker: CollisionChecker, family: Family, ref: CachedTask,
                 objects: tuple[str, ...]) -> Measured:
        """What alpha measures in `ref`, every step's paths joined, for scenes holding `objects` (sorted). Kept
        by the plan object (a weak reference tells a live plan from one whose id was reused): a worker's
        decoded entries keep theirs, so a search asks the family nothing and joins no paths."""
        key = (id(ref.plan), objects)
        if key in self._measured and self._measured[key][0]() is ref.plan:
            self._measured.move_to_end(key)
            return self._measured[key][1]
        paths, obj, reaching, goal = [], [], [], []
        for j, step in enumerate(ref.plan.steps):
            measures = {a: m for a, m in family.measures(step).items() if m.obj in objects}
            if not measures:
                continue
            trace = self.get(checker, ref, j)
            ee, arcs = trace.even_ee(tuple(measures)), trace.arcs(tuple(measures))
            for a, m in measures.items():
                paths.append(PathSet(ee[a][:, 0].copy(), arcs[a], ee[a][:1, :2].copy(), np.array([len(ee[a])])))
                obj.append(objects.index(m.obj))
                reaching.append(m.reaching)
                goal.append(m.goal or (np.nan, np.nan))
        out = Measured(PathSet.join(paths), np.array(obj, dtype=int), np.array(reaching, dtype=bool),
                       np.array(goal, dtype=float).reshape(-1, 2))
        self._measured[key] = (weakref.ref(ref.plan), out)
        self._measured.move_to_end(key)
        if len(self._measured) > MEASURED:
            self._measured.popitem(last=False)
        return out


def bound_alphas(m: Measured, xy: np.ndarray) -> np.ndarray:
    """Each subtask's alpha with collisions left out, the objects lying at `xy` (rows in the order the
    measures name them): back checking alone, and the length its path travels from the first point back
    checking keeps to the last. Replay measures the points it keeps before the first collision, on a line
    through them, so never more (same rules as Segment.alpha)."""
    n = len(m.obj)
    if n == 0:
        return np.zeros(0)
    x, lens = m.paths.x, m.paths.lens
    first = np.cumsum(lens) - lens
    d = np.where(x[first + lens - 1] >= x[first], 1.0, -1.0)  # each path's direction along x
    at_obj = xy[m.obj]
    toward = np.where(m.reaching, 1.0, -1.0)
    kept = np.repeat(toward * d, lens) * (np.repeat(at_obj[:, 0], lens) - x) >= -1e-9  # back_check, all at once
    at = np.arange(len(x))
    lo = np.minimum.reduceat(np.where(kept, at, len(x) - 1), first)
    hi = np.maximum.reduceat(np.where(kept, at, 0), first)
    some = hi > lo  # at least two points kept
    length = np.where(some, m.paths.arc[hi] - m.paths.arc[lo], 0.0)
    reach = m.reaching[:, None]
    goal = np.linalg.norm(np.where(reach, at_obj, m.goal) - np.where(reach, m.paths.start, at_obj), axis=1)
    alpha = np.clip(length / np.maximum(goal, 1e-3), 0.0, 1.0)
    return np.where(goal < 1e-3, 1.0, np.where(some, alpha, 0.0))
