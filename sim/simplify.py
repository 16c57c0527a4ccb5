"""Path simplification that reproduces: OMPL's PathSimplifier.simplify step for step (random shortcuts between
points anywhere on the path, B-spline smoothing, random vertex reduction, collapsing close vertices), driven by
the caller's generator and bounded by counts. OMPL's own draws from a generator of its own and stops on the
clock, so one plan came out in many shapes. The steps are OMPL's so that paths keep their length and their
clearance: a greedier simplifier made them half as long, and carried objects then brushed what they passed."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

Free = Callable[[np.ndarray, np.ndarray], bool]  # is the straight motion a -> b valid (b checked, a assumed)

PASSES = 4  # OMPL repeats its steps while vertex reduction still removes vertices (and the clock allows)
SHORTCUT_ROUNDS = 6  # rounds of shortcuts in a pass, while a round still shortens the path (OMPL: 1 + 5)
REDUCE_ROUNDS = 6  # rounds of vertex reduction in a pass, while a round still removes vertices (OMPL: 1 + 5)
RANGE_RATIO = 0.33  # a shortcut spans at most this share of the path (OMPL's default)
SNAP = 0.005  # a point this share of the path length from a vertex is taken as the vertex (OMPL's default)
SMOOTH_STEPS = 3  # B-spline subdivisions (OMPL's simplify uses 3)


def length(path: np.ndarray) -> float:
    """Joint-space length of a piecewise linear path [rad, m]."""
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def simplify(path: np.ndarray, free: Free, rng: np.random.Generator) -> np.ndarray:
    """Shorter and smoother, same ends; every new edge and vertex passed `free`."""
    for _ in range(PASSES):
        if len(path) < 3:
            break
        for _ in range(SHORTCUT_ROUNDS):
            path, shorter = shortcut(path, free, rng)
            if not shorter:
                break
        path = smooth(path, free, SMOOTH_STEPS, length(path) / 100)
        path, fewer = reduce_vertices(path, free, rng)
        path = collapse_close_vertices(path, free)
        for _ in range(REDUCE_ROUNDS - 1):
            if not fewer:
                break
            path, fewer = reduce_vertices(path, free, rng)
        if not fewer:
            break
    return path


def _locate(path: np.ndarray, cum: np.ndarray, s: float, snap: float) -> tuple[int, int, np.ndarray]:
    """The point at arc length s: the vertices before and after it (equal when it is, or snaps to, a vertex)."""
    k = int(np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(path) - 2))
    if s - cum[k] < snap:
        return k, k, path[k]
    if cum[k + 1] - s < snap:
        return k + 1, k + 1, path[k + 1]
    t = (s - cum[k]) / (cum[k + 1] - cum[k])
    return k, k + 1, path[k] + t * (path[k + 1] - path[k])


def shortcut(path: np.ndarray, free: Free, rng: np.random.Generator) -> tuple[np.ndarray, bool]:
    """One round of len(path) tries (OMPL's shortcutPath): two random points on the path, at most RANGE_RATIO
    of its length apart, joined straight when that is shorter and valid."""
    shorter = False
    for _ in range(len(path)):
        if len(path) < 3:
            break
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        total = cum[-1]
        s0 = rng.uniform(0.0, total)
        s1 = rng.uniform(max(0.0, s0 - RANGE_RATIO * total), min(total, s0 + RANGE_RATIO * total))
        lo_a, hi_a, a = _locate(path, cum, min(s0, s1), SNAP * total)
        lo_b, hi_b, b = _locate(path, cum, max(s0, s1), SNAP * total)
        along = cum[lo_b] - cum[hi_a] + np.linalg.norm(path[hi_a] - a) + np.linalg.norm(b - path[lo_b])
        if hi_a > lo_b or along - np.linalg.norm(b - a) < 1e-9 * max(total, 1.0) or not free(a, b):
            continue
        middle = [p for p, inner in ((a, lo_a != hi_a), (b, lo_b != hi_b)) if inner]
        path = np.vstack([path[:lo_a + 1], *[m[None, :] for m in middle], path[hi_b:]])
        shorter = True
    return path, shorter


def smooth(path: np.ndarray, free: Free, steps: int, min_change: float) -> np.ndarray:
    """B-spline smoothing (OMPL's smoothBSpline): subdivide, then pull every original vertex towards the
    midpoint of its neighbours where both new edges are valid."""
    for _ in range(steps):
        if len(path) < 3:
            break
        sub = np.empty((2 * len(path) - 1, path.shape[1]))
        sub[0::2], sub[1::2] = path, (path[:-1] + path[1:]) / 2
        moved = 0
        for i in range(2, len(sub) - 1, 2):
            target = ((sub[i - 1] + sub[i]) / 2 + (sub[i] + sub[i + 1]) / 2) / 2
            if (np.linalg.norm(sub[i] - target) > min_change and free(sub[i - 1], sub[i - 1])
                    and free(sub[i - 1], target) and free(target, sub[i + 1])):
                sub[i] = target
                moved += 1
        path = sub
        if moved == 0:
            break
    return path


def reduce_vertices(path: np.ndarray, free: Free, rng: np.random.Generator) -> tuple[np.ndarray, bool]:
    """OMPL's reduceVertices: the ends joined straight if that is valid, else len(path) tries to join two
    random vertices at most RANGE_RATIO of the vertex count apart."""
    if len(path) < 3:
        return path, False
    if free(path[0], path[-1]):
        return path[[0, -1]], True
    fewer = False
    for _ in range(len(path)):
        last = len(path) - 1
        span = 1 + int(np.floor(0.5 + len(path) * RANGE_RATIO))
        p1 = int(rng.integers(0, last + 1))
        p2 = int(rng.integers(max(p1 - span, 0), min(last, p1 + span) + 1))
        if abs(p1 - p2) < 2:
            if p1 < last - 1:
                p2 = p1 + 2
            elif p1 > 1:
                p2 = p1 - 2
            else:
                continue
        p1, p2 = min(p1, p2), max(p1, p2)
        if free(path[p1], path[p2]):
            path = np.vstack([path[:p1 + 1], path[p2:]])
            fewer = True
    return path, fewer


def collapse_close_vertices(path: np.ndarray, free: Free) -> np.ndarray:
    """OMPL's collapseCloseVertices: len(path) times, join the closest two non-neighbouring vertices straight
    when that is valid; a pair that failed is not tried again."""
    ids = np.arange(len(path))  # a vertex keeps its id as others are removed
    failed: set[tuple[int, int]] = set()
    for _ in range(len(path)):
        n = len(path)
        if n < 3:
            break
        d = np.linalg.norm(path[:, None, :] - path[None, :, :], axis=2)
        d[np.tril_indices(n, 1)] = np.inf
        for i in range(n):
            for j in range(i + 2, n):
                if (ids[i], ids[j]) in failed:
                    d[i, j] = np.inf
        i, j = (int(k) for k in np.unravel_index(int(np.argmin(d)), d.shape))
        if not np.isfinite(d[i, j]):
            break
        if free(path[i], path[j]):
            keep = np.r_[0:i + 1, j:n]
            path, ids = path[keep], ids[keep]
        else:
            failed.add((int(ids[i]), int(ids[j])))
    return path
