"""Joint-space motion planning with OMPL: state space, validity checker, planner and simplifier as separate
parts behind `plan_motion`. Plans only the joints that move, through via-points, with a planning margin, and
re-checks the final path densely without it.

Runs reproduce (DESIGN): each solve takes a seed from the caller's generator, OMPL's generators are re-seeded
from it, the planner stops after a count of iterations (the wall clock is only a safety net, and hitting it is
reported as a timeout), and the path is simplified by sim.simplify with a generator of the same seed."""

from __future__ import annotations

import contextlib
import enum
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from sim.collision import CollisionChecker, Held
from sim.simplify import simplify

ou.setLogLevel(ou.LOG_WARN)

PLAN_STEP = 0.03  # [rad] joint-space resolution of edge checks while planning
DENSE_STEP = 0.01  # [rad] resolution of the final re-check (max-norm over joints)
ITERATIONS = 2000  # planner iterations of one solve: the budget that decides, the same on every machine
SAFETY_S = 30.0  # [s] wall clock of one solve: only a safety net against a solve that runs away
PLANNERS: dict[str, Callable[[ob.SpaceInformation], ob.Planner]] = {
    "rrt": og.RRT,
    "rrtconnect": og.RRTConnect,
    "rrtstar": og.RRTstar,
}


class MotionStatus(enum.Enum):
    EXACT = "exact"
    INVALID_START = "invalid start"
    INVALID_GOAL = "invalid goal"
    NO_PATH = "no path within the planning budget"
    TIMEOUT = "timeout"  # the wall-clock safety net: the one outcome that depends on the machine
    DENSE_CHECK_FAILED = "dense check failed"


@dataclass
class MotionResult:
    status: MotionStatus
    path: np.ndarray | None  # (N, n) configurations of all robots, via-points included
    time_s: float
    collisions: list[tuple[str, str]]
    iterations: int = 0  # planner iterations over all solves of the call

    def __bool__(self) -> bool:
        return self.status is MotionStatus.EXACT


class _Budget:
    """A termination condition that counts its calls, one per planner iteration, so where a solve stops does
    not depend on the machine; the deadline only stops a solve that runs away."""

    def __init__(self, iterations: int, seconds: float) -> None:
        self.iterations = iterations
        self.used = 0
        self.deadline = time.perf_counter() + seconds
        self.timed_out = False

    def __call__(self) -> bool:
        if self.used >= self.iterations or self.timed_out:
            return True
        self.used += 1
        self.timed_out = time.perf_counter() > self.deadline
        return self.timed_out


_OMPL_SEEDING = threading.Lock()


@contextlib.contextmanager
def _ompl_seeded(seed: int) -> Iterator[None]:
    """Inside, every generator OMPL makes follows from `seed`. OMPL seeds each new generator (a planner's
    state sampler, its nearest-neighbour pivots) from one process-wide seed sequence, and RNG.setSeed restarts
    that sequence at any time, not only before the first generator exists: its error that the late seed "will
    not lead to deterministic sampling" is about generators made before, and the planner is made after it, so
    the error is silenced. The lock keeps another thread from taking seeds out of the sequence meanwhile."""
    with _OMPL_SEEDING:
        level = ou.getLogLevel()
        ou.setLogLevel(ou.LOG_NONE)
        try:
            ou.RNG.setSeed(seed)
        finally:
            ou.setLogLevel(level)
        yield


def densify(path: np.ndarray, step: float) -> np.ndarray:
    """Linear interpolation of a joint path so no joint moves more than `step` between samples."""
    out = [path[0]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        for k in range(1, n + 1):
            out.append(a + (b - a) * (k / n))
    return np.array(out)


def first_collision(checker: CollisionChecker, path: np.ndarray, allowed: np.ndarray, threshold: float,
                    held: dict[str, Held] | None, step: float) -> int | None:
    """Index into `densify(path, step)` of the first colliding sample, or None if the path is clear."""
    for i, q in enumerate(densify(path, step)):
        if not checker.is_free(q, allowed, threshold, held):
            return i
    return None


def _segment(checker: CollisionChecker, q_from: np.ndarray, q_to: np.ndarray, allowed: np.ndarray,
             held: dict[str, Held] | None, threshold: float, seed: int, budget_s: float,
             planner: str, resolution: float) -> tuple[MotionStatus, np.ndarray | None, int]:
    """One solve and its simplification: the status, the path of all robots, the planner iterations used."""
    moving = np.flatnonzero(np.abs(q_to - q_from) > 1e-9)
    if len(moving) == 0:
        return MotionStatus.EXACT, np.array([q_from, q_to]), 0
    if first_collision(checker, np.array([q_from, q_to]), allowed, threshold, held, DENSE_STEP) is None:
        return MotionStatus.EXACT, np.array([q_from, q_to]), 0
    twin = checker.twin
    # Robots that do not need to move keep still; every robot whose joints change is planned jointly.
    moving = np.concatenate([np.arange(twin.slices[a].start, twin.slices[a].stop) for a in twin.robots
                             if np.any(np.abs(q_to[twin.slices[a]] - q_from[twin.slices[a]]) > 1e-9)])
    n = len(moving)
    q_full = q_from.copy()

    def valid(state: ob.State) -> bool:
        for i in range(n):
            q_full[moving[i]] = state[i]
        return checker.is_free(q_full, allowed, threshold, held)

    with _ompl_seeded(seed):
        space = ob.RealVectorStateSpace(n)
        bounds = ob.RealVectorBounds(n)
        lo, hi = twin.lo[moving], twin.hi[moving]
        for i in range(n):
            bounds.setLow(i, float(lo[i]))
            bounds.setHigh(i, float(hi[i]))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(valid)
        si.setStateValidityCheckingResolution(resolution / space.getMaximumExtent())
        si.setup()
        start, goal = si.allocState(), si.allocState()
        for i in range(n):
            start[i] = float(q_from[moving[i]])
            goal[i] = float(q_to[moving[i]])
        if not valid(start):
            return MotionStatus.INVALID_START, None, 0
        if not valid(goal):
            return MotionStatus.INVALID_GOAL, None, 0
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(start, goal)
        algo = PLANNERS[planner](si)
        algo.setProblemDefinition(pdef)
        algo.setup()
        budget = _Budget(ITERATIONS, budget_s)
        algo.solve(ob.PlannerTerminationCondition(budget))
    if not pdef.hasExactSolution():
        return (MotionStatus.TIMEOUT if budget.timed_out else MotionStatus.NO_PATH), None, budget.used
    solution = pdef.getSolutionPath()
    reduced = np.array([[solution.getState(k)[i] for i in range(n)] for k in range(solution.getStateCount())])
    a, b = si.allocState(), si.allocState()

    def free(qa: np.ndarray, qb: np.ndarray) -> bool:
        for i in range(n):
            a[i] = float(qa[i])
            b[i] = float(qb[i])
        return si.checkMotion(a, b)

    reduced = simplify(reduced, free, np.random.default_rng(seed))
    states = np.repeat(q_from[None, :], len(reduced), axis=0)
    states[:, moving] = reduced
    return MotionStatus.EXACT, states, budget.used


def plan_motion(checker: CollisionChecker, q_start: np.ndarray, via: list[np.ndarray], allowed: np.ndarray,
                held: dict[str, Held] | None = None, budget_s: float = SAFETY_S, planner: str = "rrtconnect",
                attempts: int = 3, *, rng: np.random.Generator) -> MotionResult:
    """Plan q_start -> via[0] -> ... -> via[-1] (the goal). Each segment is planned with the margin (or, when
    its ends sit inside the margin, without it) and the whole path is re-checked densely without margin.

    Every solve takes its seed from `rng`, so a generator in the same state gives the same path on any machine
    and after any other planning. `budget_s` is one solve's wall-clock safety net [s]: a solve that reaches it
    ends the call as a timeout, since any later attempt would depend on the machine."""
    t0 = time.perf_counter()
    pieces = [q_start[None, :]]
    q_from = q_start
    iterations = 0
    for q_to in via:
        for attempt in range(attempts):
            seed = int(rng.integers(1, 2**31))
            threshold = checker.margin
            ends_ok = (checker.is_free(q_from, allowed, threshold, held)
                       and checker.is_free(q_to, allowed, threshold, held))
            if not ends_ok:
                threshold = 0.0
            # A path that fails the dense re-check is planned again with finer edge checks.
            status, seg, used = _segment(checker, q_from, q_to, allowed, held, threshold, seed, budget_s, planner,
                                         PLAN_STEP / 2**attempt)
            iterations += used
            if status is not MotionStatus.EXACT or seg is None:  # _segment returns a path exactly when EXACT
                if status in (MotionStatus.INVALID_START, MotionStatus.INVALID_GOAL):
                    bad = q_from if status is MotionStatus.INVALID_START else q_to
                    return MotionResult(status, None, time.perf_counter() - t0,
                                        checker.collisions(bad, allowed, 0.0, held), iterations)
                if status is MotionStatus.TIMEOUT:
                    return MotionResult(status, None, time.perf_counter() - t0, [], iterations)
                continue
            hit = first_collision(checker, seg, allowed, 0.0, held, DENSE_STEP)
            if hit is None:
                break
            status = MotionStatus.DENSE_CHECK_FAILED
        else:
            return MotionResult(status, None, time.perf_counter() - t0, [], iterations)
        pieces.append(seg[1:])
        q_from = q_to
    return MotionResult(MotionStatus.EXACT, np.concatenate(pieces), time.perf_counter() - t0, [], iterations)
