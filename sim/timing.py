"""Time-parametrisation of a planned joint path: the fastest motion along it that keeps every joint within its
velocity and acceleration limits (TOPP-RA, Pham & Pham 2018, through the toppra library), sampled every DT for
a controller, starting and ending at rest. All robots of a step share one path, so they start and end together.

A path that turns back (its direction changes by more than 90 degrees at a vertex) must stop there anyway: it is
timed piece by piece between such turns. Each piece is interpolated by a spline through its vertices densified
along the planned segments, on grid points toppra proposes where the spline bends; where that spline would leave
the planned path by more than DEVIATION_TOL (a sharp corner), the piece is timed segment by segment instead,
stopping at every vertex, which follows it exactly."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import toppra as ta

from sim.motion import densify

DT = 0.04  # [s] sample period of a timed trajectory
SPLINE_STEP = 0.05  # [rad or m] vertex spacing of the densified path the spline runs through
DEVIATION_TOL = 0.01  # [rad or m] how far the spline may leave the planned path
GRID_ERR, GRID_SEG = 1e-3, 0.01  # toppra's grid: interpolation error and spacing along s in [0, 1]
TURN_COS = 0.0  # a vertex where the direction turns by more than 90 degrees (cosine below this) is a stop
# TOPP-RA keeps the limits at its grid points only; where a piece starts and stops from rest it needs them close
# (with its proposed grid alone, the last 2 % of a piece could brake at six times a joint's limit).
END_GRID = np.concatenate([np.linspace(0.0, 0.02, 21), np.linspace(0.98, 1.0, 21)])
LIMIT_SCALE = 0.98  # plan inside the limits, so sampling never reports a value past them
VMAX_CONSTANT = 0.5  # [rad/s, m/s] the former timing: every segment at this speed (kept for benchmarks)

ta.setup_logging("ERROR")  # a path toppra cannot parametrise is timed along its segments: no news


@dataclass(frozen=True)
class Timed:
    """Samples of a timed path: positions, velocities and accelerations at times `t` [s] from its start."""

    t: np.ndarray  # (N,)
    q: np.ndarray  # (N, n)
    qd: np.ndarray | None  # (N, n); None: piecewise linear (the constant timing)
    qdd: np.ndarray | None


def _distinct(path: np.ndarray) -> np.ndarray:
    keep = np.concatenate([[True], np.max(np.abs(np.diff(path, axis=0)), axis=1) > 1e-9])
    return path[keep]


def _at_rest(q: np.ndarray) -> Timed:
    z = np.zeros((1, q.shape[-1]))
    return Timed(np.zeros(1), q.reshape(1, -1), z, z.copy())


def _samples(duration: float) -> np.ndarray:
    """Every DT from 0, and the end; a sample closer than DT / 2 to the end is left out, so that no two points
    are nearly simultaneous (a controller refuses a step in position taken in no time)."""
    t = np.arange(0.0, duration, DT)
    if len(t) > 1 and duration - t[-1] < DT / 2:
        t = t[:-1]
    return np.concatenate([t, [duration]]) if duration > 0 else np.zeros(1)


@cache
def _constraints(vmax_bytes: bytes, amax_bytes: bytes) -> list:
    """toppra's limit constraints of one cell, built once (building one formats every limit into a message)."""
    vmax, amax = np.frombuffer(vmax_bytes), np.frombuffer(amax_bytes)
    return [ta.constraint.JointVelocityConstraint(np.column_stack([-vmax, vmax]) * LIMIT_SCALE),
            ta.constraint.JointAccelerationConstraint(np.column_stack([-amax, amax]) * LIMIT_SCALE)]


def _toppra(path: np.ndarray, vmax: np.ndarray, amax: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> Timed | None:
    dense = densify(path, SPLINE_STEP)
    s = np.concatenate([[0.0], np.cumsum(np.max(np.abs(np.diff(dense, axis=0)), axis=1))])
    spline = ta.SplineInterpolator(s / s[-1], dense)
    grid = np.unique(np.concatenate([ta.interpolator.propose_gridpoints(spline, max_err_threshold=GRID_ERR,
                                                                        max_seg_length=GRID_SEG), END_GRID]))
    constraints = _constraints(vmax.tobytes(), amax.tobytes())
    traj = ta.algorithm.TOPPRA(constraints, spline, gridpoints=grid,
                               parametrizer="ParametrizeConstAccel").compute_trajectory(0, 0)
    if traj is None:
        return None
    # TOPP-RA meets the limits at its grid points; between them the spline's curvature may ask more. Slowing the
    # whole motion down by k divides velocities by k, accelerations by k^2: k grows until the samples keep the
    # limits and agree with each other as the validator holds them to (sim/validate.py).
    k, duration = 1.0, float(traj.duration)
    for _ in range(5):
        t = _samples(duration * k)
        q, qd, qdd = traj(t / k), traj(t / k, 1) / k, traj(t / k, 2) / k**2
        q[0], q[-1] = path[0], path[-1]
        qd[0] = qd[-1] = qdd[0] = qdd[-1] = 0.0
        over = excess(t, q, qd, qdd, vmax, amax)
        if over <= 1.0:
            break
        k *= over * 1.001
    else:
        return None
    on_path = densify(path, DEVIATION_TOL / 2)
    deviation = max(float(np.min(np.max(np.abs(on_path - x), axis=1))) for x in q)
    # A path vertex on a joint limit: the spline may dip past it. Clipping it there would stop the joint in no
    # time (a velocity jump no controller follows): such a piece is timed along its segments instead.
    if deviation > DEVIATION_TOL or np.any(q < lo) or np.any(q > hi):
        return None
    return Timed(t, q, qd, qdd)


def excess(t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, vmax: np.ndarray,
           amax: np.ndarray) -> float:
    """By how much samples pass the limits, as the factor their time must stretch by: the velocities, the
    accelerations, and what the samples say of the motion between them (a velocity change over h within A h,
    the positions within A h^2 / 4 of the trapezoid of the velocities); velocities shrink by the factor,
    the rest by its square."""
    h = np.diff(t)[:, None]
    rates = [np.abs(qdd) / amax, np.abs(np.diff(qd, axis=0)) / (amax * h),
             np.abs(np.diff(q, axis=0) - (qd[1:] + qd[:-1]) / 2 * h) / (amax * h**2 / 4)]
    return max(float(np.max(np.abs(qd) / vmax)), float(np.sqrt(max(float(np.max(r)) for r in rates))))


def _segments(path: np.ndarray, vmax: np.ndarray, amax: np.ndarray) -> Timed:
    """Each straight segment on its own: every joint moves in proportion, accelerating and braking at the limit
    of the joint that binds, resting at every vertex (a trapezoid, or a triangle for a short segment)."""
    ts, qs, qds, qdds, t0 = [np.zeros(1)], [path[:1]], [np.zeros((1, path.shape[1]))], [], 0.0
    for a, b in zip(path[:-1], path[1:], strict=True):
        dq = b - a
        moving = np.abs(dq) > 1e-12
        v = float(np.min(vmax[moving] / np.abs(dq[moving]))) * LIMIT_SCALE  # along s in [0, 1]
        acc = float(np.min(amax[moving] / np.abs(dq[moving]))) * LIMIT_SCALE
        t_acc = min(v / acc, np.sqrt(1.0 / acc))
        v_top = acc * t_acc
        duration = 2 * t_acc + max(0.0, (1.0 - acc * t_acc**2) / v_top)
        t = _samples(duration)[1:]
        up, down = t < t_acc, t > duration - t_acc
        s = np.where(up, 0.5 * acc * t**2, np.where(down, 1.0 - 0.5 * acc * (duration - t) ** 2,
                                                      0.5 * acc * t_acc**2 + v_top * (t - t_acc)))
        sd = np.where(up, acc * t, np.where(down, acc * (duration - t), v_top))
        sdd = np.where(up, acc, np.where(down, -acc, 0.0))
        ts.append(t0 + t)
        qs.append(a + s[:, None] * dq)
        qds.append(sd[:, None] * dq)
        qdds.append(sdd[:, None] * dq)
        qds[-1][-1] = 0.0
        t0 += duration
    qdd = np.concatenate([np.zeros((1, path.shape[1])), *qdds])
    qdd[-1] = 0.0
    return Timed(np.concatenate(ts), np.concatenate(qs), np.concatenate(qds), qdd)


def _turns(path: np.ndarray) -> list[np.ndarray]:
    """The path cut at every vertex where it turns back, each piece sharing its end vertex with the next."""
    d = np.diff(path, axis=0)
    n = np.linalg.norm(d, axis=1)
    cos = np.sum(d[1:] * d[:-1], axis=1) / (n[1:] * n[:-1])
    cuts = [0, *(np.flatnonzero(cos < TURN_COS) + 1), len(path) - 1]
    return [path[a:b + 1] for a, b in zip(cuts[:-1], cuts[1:], strict=True)]


def chain(pieces: list[Timed]) -> Timed:
    """Timed pieces one after the other, each starting where (and when) the one before ended."""
    t, q, qd, qdd, t0 = [], [], [], [], 0.0
    for k, p in enumerate(pieces):
        first = 0 if k == 0 else 1
        t.append(t0 + p.t[first:])
        q.append(p.q[first:])
        if p.qd is not None and p.qdd is not None:  # a timed piece has both rates or neither
            qd.append(p.qd[first:])
            qdd.append(p.qdd[first:])
        t0 += float(p.t[-1])
    rates = len(qd) == len(pieces)
    return Timed(np.concatenate(t), np.concatenate(q), np.concatenate(qd) if rates else None,
                 np.concatenate(qdd) if rates else None)


def time_path(path: np.ndarray, vmax: np.ndarray, amax: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              exact: bool = False) -> Timed:
    """The time-optimal trajectory along `path` (N, n), from rest to rest, within `vmax` and `amax` (n,) and the
    joint ranges `lo` .. `hi` (a spline may swing past a joint limit the path touches); `exact`: along the
    segments themselves, resting at every vertex."""
    path = _distinct(np.asarray(path, dtype=float))
    if len(path) < 2:
        return _at_rest(path[0])
    if exact:
        return _segments(path, vmax, amax)
    return chain([_toppra(p, vmax, amax, lo, hi) or _segments(p, vmax, amax) for p in _turns(path)])


def constant_timing(path: np.ndarray) -> Timed:
    """The former timing, for comparison: each segment at VMAX_CONSTANT on its slowest joint (rad/s, or m/s
    on a rail), at least 10 ms, velocities jumping at every vertex."""
    dt = np.max(np.abs(np.diff(path, axis=0)), axis=1) / VMAX_CONSTANT
    return Timed(np.concatenate([[0.0], np.cumsum(np.maximum(dt, 0.01))]), np.asarray(path, dtype=float), None, None)
