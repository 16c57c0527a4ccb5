"""Joint-space motion planning with OMPL: state space, validity checker, planner and simplifier as separate
parts behind `plan_motion`. Plans only the joints that move, through via-points, with a planning margin, and
re-checks the final path densely without it."""

from __future__ import annotations

import enum
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from sim.collision import CollisionChecker, Held

ou.setLogLevel(ou.LOG_WARN)

PLAN_STEP = 0.03  # [rad] joint-space resolution of edge checks while planning
DENSE_STEP = 0.01  # [rad] resolution of the final re-check (max-norm over joints)
PLANNERS: dict[str, Callable[[ob.SpaceInformation], ob.Planner]] = {
    "rrt": og.RRT,
    "rrtconnect": og.RRTConnect,
    "rrtstar": og.RRTstar,
}


class MotionStatus(enum.Enum):
    EXACT = "exact"
    INVALID_START = "invalid start"
    INVALID_GOAL = "invalid goal"
    TIMEOUT = "timeout"
    DENSE_CHECK_FAILED = "dense check failed"


@dataclass
class MotionResult:
    status: MotionStatus
    path: np.ndarray | None  # (N, n) configurations of all robots, via-points included
    time_s: float
    collisions: list[tuple[str, str]]

    def __bool__(self) -> bool:
        return self.status is MotionStatus.EXACT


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
             held: dict[str, Held] | None, threshold: float, budget_s: float,
             planner: str, resolution: float) -> tuple[MotionStatus, np.ndarray | None]:
    moving = np.flatnonzero(np.abs(q_to - q_from) > 1e-9)
    if len(moving) == 0:
        return MotionStatus.EXACT, np.array([q_from, q_to])
    if first_collision(checker, np.array([q_from, q_to]), allowed, threshold, held, DENSE_STEP) is None:
        return MotionStatus.EXACT, np.array([q_from, q_to])
    twin = checker.twin
    # Robots that do not need to move keep still; every robot whose joints change is planned jointly.
    moving = np.concatenate([np.arange(twin.slices[a].start, twin.slices[a].stop) for a in twin.robots
                             if np.any(np.abs(q_to[twin.slices[a]] - q_from[twin.slices[a]]) > 1e-9)])
    n = len(moving)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    lo, hi = twin.lo[moving], twin.hi[moving]
    for i in range(n):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    q_full = q_from.copy()

    def valid(state: ob.State) -> bool:
        for i in range(n):
            q_full[moving[i]] = state[i]
        return checker.is_free(q_full, allowed, threshold, held)

    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(resolution / space.getMaximumExtent())
    si.setup()
    start, goal = si.allocState(), si.allocState()
    for i in range(n):
        start[i] = float(q_from[moving[i]])
        goal[i] = float(q_to[moving[i]])
    if not valid(start):
        return MotionStatus.INVALID_START, None
    if not valid(goal):
        return MotionStatus.INVALID_GOAL, None
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(start, goal)
    algo = PLANNERS[planner](si)
    algo.setProblemDefinition(pdef)
    algo.setup()
    status = algo.solve(budget_s)
    if not pdef.hasExactSolution():
        return MotionStatus.TIMEOUT, None
    del status
    path = pdef.getSolutionPath()
    og.PathSimplifier(si).simplify(path, min(0.5, budget_s / 2))
    states = np.empty((path.getStateCount(), len(q_from)))
    for k in range(path.getStateCount()):
        s = path.getState(k)
        states[k] = q_from
        for i in range(n):
            states[k, moving[i]] = s[i]
    return MotionStatus.EXACT, states


def plan_motion(checker: CollisionChecker, q_start: np.ndarray, via: list[np.ndarray], allowed: np.ndarray,
                held: dict[str, Held] | None = None, budget_s: float = 3.0, planner: str = "rrtconnect",
                attempts: int = 3) -> MotionResult:
    """Plan q_start -> via[0] -> ... -> via[-1] (the goal). Each segment is planned with the margin (or, when
    its ends sit inside the margin, without it) and the whole path is re-checked densely without margin."""
    t0 = time.perf_counter()
    pieces = [q_start[None, :]]
    q_from = q_start
    for q_to in via:
        for attempt in range(attempts):
            threshold = checker.margin
            ends_ok = (checker.is_free(q_from, allowed, threshold, held)
                       and checker.is_free(q_to, allowed, threshold, held))
            if not ends_ok:
                threshold = 0.0
            # A path that fails the dense re-check is planned again with finer edge checks.
            status, seg = _segment(checker, q_from, q_to, allowed, held, threshold, budget_s, planner,
                                   PLAN_STEP / 2**attempt)
            if status is not MotionStatus.EXACT:
                if status in (MotionStatus.INVALID_START, MotionStatus.INVALID_GOAL):
                    bad = q_from if status is MotionStatus.INVALID_START else q_to
                    return MotionResult(status, None, time.perf_counter() - t0,
                                        checker.collisions(bad, allowed, 0.0, held))
                continue
            hit = first_collision(checker, seg, allowed, 0.0, held, DENSE_STEP)
            if hit is None:
                break
            status = MotionStatus.DENSE_CHECK_FAILED
        else:
            return MotionResult(status, None, time.perf_counter() - t0, [])
        pieces.append(seg[1:])
        q_from = q_to
    return MotionResult(MotionStatus.EXACT, np.concatenate(pieces), time.perf_counter() - t0, [])
