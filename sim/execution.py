"""Execution of a planned trajectory in MuJoCo physics: position control along the joint path, welds
switched on at grasps and off at releases. It plans nothing; it returns a trace."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from sim.plan import Trajectory
from sim.twin import Twin

HOLD_TOL = 0.01  # [rad] tracking error under which a robot counts as arrived
MAX_HOLD_S = 1.0  # [s] longest wait for arrival before a grasp or at the end
GRASP_SETTLE_S = 0.15  # [s] after a weld goes on
RELEASE_SETTLE_S = 0.4  # [s] after a weld goes off, for the object to drop and rest
GRIPPER_CLOSED, GRIPPER_OPEN = 1.0, 0.0


@dataclass
class ExecutionTrace:
    sim_time_s: float  # simulated time
    physics_steps: int
    max_tracking_error: float  # [rad] worst joint error seen at a trajectory point


def _hold(twin: Twin, q_target: np.ndarray, max_s: float, min_s: float = 0.0) -> int:
    m, d = twin.model, twin.data
    d.ctrl[twin.ctrl_ids] = q_target
    steps = 0
    max_steps = int(max_s / m.opt.timestep)
    min_steps = int(min_s / m.opt.timestep)
    while steps < max_steps:
        mujoco.mj_step(m, d)
        steps += 1
        if steps >= min_steps and steps % 10 == 0 and np.max(np.abs(d.qpos[twin.qadr] - q_target)) < HOLD_TOL:
            break
    return steps


def execute(twin: Twin, traj: Trajectory) -> ExecutionTrace:
    """Follow `traj` with the position actuators, interpolating ctrl every physics step."""
    m, d = twin.model, twin.data
    dt = m.opt.timestep
    t_start = d.time
    steps = 0
    worst = 0.0
    events: dict[int, list] = {}
    for e in traj.events:
        events.setdefault(e.index, []).append(e)
        if e.grasp:
            twin.ghost(e.obj, True)  # from the start of the approach, as the planner allowed the contact
    for i in range(len(traj.t)):
        if i > 0:
            n = max(1, int(round((traj.t[i] - traj.t[i - 1]) / dt)))
            a, b = traj.q[i - 1], traj.q[i]
            for k in range(1, n + 1):
                d.ctrl[twin.ctrl_ids] = a + (b - a) * (k / n)
                mujoco.mj_step(m, d)
            steps += n
        if i in events:
            steps += _hold(twin, traj.q[i], MAX_HOLD_S)
            for e in events[i]:
                r = twin.robots[e.agent]
                if e.grasp:
                    twin.grasp(e.agent, e.obj)
                    if r.gripper is not None:
                        d.ctrl[r.gripper] = GRIPPER_CLOSED
                else:
                    twin.release(e.agent, e.obj)
                    if r.gripper is not None:
                        d.ctrl[r.gripper] = GRIPPER_OPEN
            settle = max(RELEASE_SETTLE_S if not e.grasp else GRASP_SETTLE_S for e in events[i])
            steps += _hold(twin, traj.q[i], settle, min_s=settle)
            for e in events[i]:
                if not e.grasp:
                    twin.ghost(e.obj, False)
        worst = max(worst, float(np.max(np.abs(d.qpos[twin.qadr] - traj.q[i]))))
    steps += _hold(twin, traj.q[-1], MAX_HOLD_S)
    return ExecutionTrace(d.time - t_start, steps, worst)
