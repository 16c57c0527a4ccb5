"""Small rigid-body helpers. Quaternions are MuJoCo's (w, x, y, z); positions in [m], angles in [rad]."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import numpy.typing as npt


def quat_from_yaw(yaw: float) -> np.ndarray:
    """Rotation about world z by `yaw` [rad]."""
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def yaw_from_quat(quat: npt.ArrayLike) -> float:
    """The heading of a frame's x axis in the world xy plane [rad]."""
    w, x, y, z = np.asarray(quat, dtype=float)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def quat_mul(q1: npt.ArrayLike, q2: npt.ArrayLike) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, np.asarray(q1, dtype=float), np.asarray(q2, dtype=float))
    return out


def quat_conj(q: npt.ArrayLike) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_to_mat(q: npt.ArrayLike) -> np.ndarray:
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, np.asarray(q, dtype=float))
    return out.reshape(3, 3)


def mat_to_quat(R: npt.ArrayLike) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mat2Quat(out, np.asarray(R, dtype=float).reshape(9))
    return out


def quat_error(q_target: npt.ArrayLike, q_current: npt.ArrayLike) -> np.ndarray:
    """Rotation vector (world frame) that turns `q_current` into `q_target`."""
    dq = quat_mul(q_target, quat_conj(q_current))
    if dq[0] < 0:
        dq = -dq
    vec = np.empty(3)
    mujoco.mju_quat2Vel(vec, dq, 1.0)
    return vec


def angle_between(q1: npt.ArrayLike, q2: npt.ArrayLike) -> float:
    """Geodesic angle between two orientations [rad]."""
    return float(np.linalg.norm(quat_error(q1, q2)))


def slerp(q1: npt.ArrayLike, q2: npt.ArrayLike, s: float) -> np.ndarray:
    """Spherical interpolation from q1 (s = 0) to q2 (s = 1)."""
    q1, q2 = np.asarray(q1, dtype=float), np.asarray(q2, dtype=float)
    dot = float(np.dot(q1, q2))
    if dot < 0:
        q2, dot = -q2, -dot
    if dot > 0.9995:
        q = q1 + s * (q2 - q1)
        return q / np.linalg.norm(q)
    theta = math.acos(dot)
    return (math.sin((1 - s) * theta) * q1 + math.sin(s * theta) * q2) / math.sin(theta)


def relative_pose(
    p_world_a: npt.ArrayLike, q_world_a: npt.ArrayLike, p_world_b: npt.ArrayLike, q_world_b: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Pose of frame b expressed in frame a."""
    q_a_inv = quat_conj(q_world_a)
    p = quat_to_mat(q_world_a).T @ (np.asarray(p_world_b, dtype=float) - np.asarray(p_world_a, dtype=float))
    return p, quat_mul(q_a_inv, q_world_b)


def compose(
    p_world_a: npt.ArrayLike, q_world_a: npt.ArrayLike, p_a_b: npt.ArrayLike, q_a_b: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Pose of frame b in the world, given frame a in the world and b in a."""
    p = np.asarray(p_world_a, dtype=float) + quat_to_mat(q_world_a) @ np.asarray(p_a_b, dtype=float)
    return p, quat_mul(q_world_a, q_a_b)
