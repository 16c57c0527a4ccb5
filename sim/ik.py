"""Damped-least-squares inverse kinematics of one robot's end-effector site, rail included (if the robot has
one), within joint limits, with restarts, over a set of acceptable orientations, preferring collision-free
solutions."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import mujoco
import numpy as np

from sim.collision import CollisionChecker, Held
from sim.geometry import quat_error

POS_TOL = 1e-3  # [m]
ROT_TOL = 5e-3  # [rad]
DAMPING = 0.05
MAX_ITER = 120
RESTARTS = 12
MAX_STEP = 0.4  # [rad] or [m] per iteration, on the joint-space norm
# [rad or m] IK keeps this far inside every joint's range: a goal on a limit leaves the timed spline no room, and
# it dips past the limit by up to a few mrad (measured: 0.1 to 3 mrad in Pack), so the phase is timed stopping
# at every vertex.
LIMIT_MARGIN = 0.005


class IKStatus(enum.Enum):
    SOLVED = "solved"  # converged and collision-free
    COLLIDING = "colliding"  # converged, but every converged solution collides
    FAILED = "failed"  # did not converge


@dataclass(frozen=True)
class IKResult:
    status: IKStatus
    q: np.ndarray | None  # the full configuration (all robots) with this agent's joints solved
    quat_index: int = -1
    error: float = float("inf")

    def __bool__(self) -> bool:
        return self.status is IKStatus.SOLVED


def _converge(checker: CollisionChecker, agent: str, q: np.ndarray, p_target: np.ndarray,
              quat_target: np.ndarray) -> tuple[bool, float]:
    """Iterate DLS from `q` (updated in place); True when within tolerance."""
    twin = checker.twin
    r = twin.robots[agent]
    sl = twin.slices[agent]
    m, d = checker.model, checker.data
    jacp = np.zeros((3, m.nv))
    jacr = np.zeros((3, m.nv))
    quat = np.empty(4)
    err = np.inf
    for _ in range(MAX_ITER):
        d.qpos[r.qadr] = q[sl]
        mujoco.mj_kinematics(m, d)
        e_pos = p_target - d.site_xpos[r.ee_site]
        mujoco.mju_mat2Quat(quat, d.site_xmat[r.ee_site])
        e_rot = quat_error(quat_target, quat)
        err_pos, err_rot = float(np.linalg.norm(e_pos)), float(np.linalg.norm(e_rot))
        err = err_pos + 0.1 * err_rot
        if err_pos < POS_TOL and err_rot < ROT_TOL:
            return True, err
        mujoco.mj_comPos(m, d)
        mujoco.mj_jacSite(m, d, jacp, jacr, r.ee_site)
        J = np.vstack([jacp[:, r.dofadr], jacr[:, r.dofadr]])
        e = np.concatenate([e_pos, e_rot])
        dq = J.T @ np.linalg.solve(J @ J.T + DAMPING**2 * np.eye(6), e)
        norm = np.linalg.norm(dq)
        if norm > MAX_STEP:
            dq *= MAX_STEP / norm
        q[sl] = np.clip(q[sl] + dq, r.lo + LIMIT_MARGIN, r.hi - LIMIT_MARGIN)
    return False, err


def solve_ik(checker: CollisionChecker, agent: str, p_target: np.ndarray, quats: list[np.ndarray],
             q_context: np.ndarray, allowed: np.ndarray, rng: np.random.Generator,
             held: dict[str, Held] | None = None, restarts: int = RESTARTS) -> IKResult:
    """Solve the agent's joints so its ee site reaches `p_target` in one of `quats` (best first); other robots
    stay as in `q_context`. Seeds: the current joints, home (with the rail under the target), random restarts."""
    twin = checker.twin
    r = twin.robots[agent]
    sl = twin.slices[agent]
    p_target = np.asarray(p_target, dtype=float)
    home_seed = r.home.copy()
    if r.rail:
        checker.set_configuration(_with(q_context, sl, home_seed), held)
        home_ee_x = checker.data.site_xpos[r.ee_site][0] - home_seed[0]
        home_seed[0] = np.clip(p_target[0] - home_ee_x, r.lo[0] + LIMIT_MARGIN, r.hi[0] - LIMIT_MARGIN)
    seeds = [q_context[sl].copy(), home_seed]
    for _ in range(restarts):
        base = seeds[1] if rng.random() < 0.5 else seeds[0]
        s = base + rng.uniform(-0.6, 0.6, size=len(base))
        if r.rail:  # the rail moves less than the arm's joints turn [m vs rad]
            s[0] = base[0] + rng.uniform(-0.3, 0.3)
        seeds.append(np.clip(s, r.lo + LIMIT_MARGIN, r.hi - LIMIT_MARGIN))
    fallback: IKResult | None = None
    best_err = np.inf
    for seed in seeds:
        for i, quat in enumerate(quats):
            q = q_context.copy()
            q[sl] = seed
            ok, err = _converge(checker, agent, q, p_target, np.asarray(quat, dtype=float))
            best_err = min(best_err, err)
            if not ok:
                continue
            if checker.is_free(q, allowed, threshold=0.0, held=held):
                return IKResult(IKStatus.SOLVED, q, i, err)
            if fallback is None:
                fallback = IKResult(IKStatus.COLLIDING, q, i, err)
    return fallback if fallback is not None else IKResult(IKStatus.FAILED, None, -1, best_err)


def _with(q: np.ndarray, sl: slice, values: np.ndarray) -> np.ndarray:
    out = q.copy()
    out[sl] = values
    return out
