"""Timed trajectories keep every joint within its velocity and acceleration limits, their velocities are the
derivative of their positions, they start and end at rest, and they follow the planned path."""

from __future__ import annotations

import numpy as np
import pytest

from sim.execution import execute
from sim.families import load
from sim.motion import densify
from sim.runner import Cell
from sim.timing import DEVIATION_TOL, time_path

PANDA_V = np.array([1.0, 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
PANDA_A = np.array([2.0, 15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])


def kinematic_faults(t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, vmax: np.ndarray,
                     amax: np.ndarray) -> list[str]:
    """What a controller would reject: limits exceeded, or positions that velocities do not integrate to.
    Over one sample period h with |qdd| <= A the trapezoid rule errs by at most A h^2 / 4."""
    out = []
    if np.any(np.abs(qd) > vmax * (1 + 1e-6)):
        out.append(f"velocity over its limit by {np.max(np.abs(qd) / vmax):.4f}x")
    if np.any(np.abs(qdd) > amax * (1 + 1e-6)):
        out.append(f"acceleration over its limit by {np.max(np.abs(qdd) / amax):.4f}x")
    h = np.diff(t)[:, None]
    integrated = (qd[1:] + qd[:-1]) / 2 * h
    slack = amax * h**2 / 4 + 1e-5
    err = np.abs(np.diff(q, axis=0) - integrated)
    if np.any(err > slack):
        i, j = (int(v[0]) for v in np.nonzero(err > slack))
        out.append(f"point {i} joint {j}: moves {np.diff(q, axis=0)[i, j]:.5f}, its velocities say "
                   f"{integrated[i, j]:.5f}")
    if np.any(np.abs(qd[[0, -1]]) > 0) or np.any(np.abs(qdd[[0, -1]]) > 0):
        out.append("does not start and end at rest")
    return out


@pytest.mark.parametrize("seed", range(8))
def test_a_random_path_is_timed_within_the_limits_and_follows_it(seed: int) -> None:
    rng = np.random.default_rng(seed)
    path = np.cumsum(rng.uniform(-0.6, 0.6, size=(rng.integers(2, 8), 8)), axis=0)
    lo, hi = np.full(8, -10.0), np.full(8, 10.0)
    timed = time_path(path, PANDA_V, PANDA_A, lo, hi)
    assert kinematic_faults(timed.t, timed.q, timed.qd, timed.qdd, PANDA_V, PANDA_A) == []
    assert np.allclose(timed.q[0], path[0]) and np.allclose(timed.q[-1], path[-1])
    on_path = densify(path, DEVIATION_TOL / 4)
    assert max(float(np.min(np.max(np.abs(on_path - x), axis=1))) for x in timed.q) <= DEVIATION_TOL * 1.01
    binding = np.max(np.abs(timed.qd) / PANDA_V)
    assert binding > 0.5, "time-optimal: some joint gets near its velocity limit on a long path"


def test_the_exact_timing_stops_at_every_vertex() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    vmax, amax = np.array([1.0, 1.0]), np.array([2.0, 2.0])
    timed = time_path(path, vmax, amax, np.full(2, -5.0), np.full(2, 5.0), exact=True)
    assert kinematic_faults(timed.t, timed.q, timed.qd, timed.qdd, vmax, amax) == []
    corner = int(np.argmin(np.linalg.norm(timed.q - path[1], axis=1)))
    assert np.allclose(timed.q[corner], path[1]) and np.allclose(timed.qd[corner], 0.0)
    assert np.all(np.abs(timed.q[:corner, 1]) < 1e-9), "the first segment is followed exactly"


@pytest.mark.parametrize("family", ["sort_cubes", "pack_grocery"])
def test_every_point_of_an_expert_plan_keeps_each_joints_limits(family: str) -> None:
    cell = Cell(load(family))
    for seed in (0, 1):
        outcome = cell.run_expert(cell.family.sample(seed), seed)
        assert outcome.success
        twin = cell.twin
        for n, step in enumerate(outcome.plan.steps):
            tr = step.trajectory
            assert tr.qd is not None and tr.qdd is not None
            faults = kinematic_faults(tr.t, tr.q, tr.qd, tr.qdd, twin.vmax, twin.amax)
            assert faults == [], f"{family} seed {seed} step {n + 1}: {faults}"
            assert np.all(tr.q >= twin.lo - 1e-9) and np.all(tr.q <= twin.hi + 1e-9)
        # Replayed in physics: a step ends with what it released at rest (a release waits until it rests).
        cell.reset(cell.family.sample(seed))
        for step in outcome.plan.steps:
            assert not execute(cell.twin, step.trajectory).faults
            released = [e.obj for e in step.trajectory.events if not e.grasp]
            assert cell.twin.moving(released) == []


def test_the_check_catches_velocities_that_are_not_the_positions_derivative() -> None:
    path = np.array([[0.0] * 8, [1.0] * 8])
    timed = time_path(path, PANDA_V, PANDA_A, np.full(8, -5.0), np.full(8, 5.0))
    assert kinematic_faults(timed.t, timed.q, timed.qd * 0.8, timed.qdd * 0.8, PANDA_V, PANDA_A)
