"""The plan validator: a plan exactly as stored, checked on a given scene. It re-plans nothing: every step's
trajectory must start where the robots are, stay within joint limits and clear of collisions when traced densely
(carried objects carried), and then run in physics with every grasp at its object and every object no robot
handles left in place; the family's rules hold at each step and its success rule at the end.

This is what stands between a plan and a robot: every step the twin executes while planning runs through
check_step as it will be served (Cell.run_step), so the plan's one run from the initial scene is its validation;
controllers run validate_plan, the same checks step after step (`meco sim validate`, `POST /v1/plans/validate`),
on the scene in front of them."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from sim.collision import Held
from sim.execution import ExecutionTrace, execute
from sim.motion import DENSE_STEP, densify, first_collision
from sim.plan import Plan, Step, Trajectory
from sim.reasons import Reason, rule_reasons
from sim.task import TaskSpec
from sim.twin import Twin

if TYPE_CHECKING:  # a Cell runs its steps through check_step (sim/runner.py)
    from sim.runner import Cell

START_TOL = 0.02  # [rad or m] a step's first point may differ this much from where the robots stand
LIMIT_TOL = 1e-6  # [rad or m] rounding allowance at a joint limit
RATE_TOL = 1e-3  # share of a velocity or acceleration limit a stored value may pass it by (rounding)
RESOLUTION = 1e-6  # [rad, m, s] how finely plans carry positions and times (sim.plan: 6 decimals)
RATE_SLACK = 1e-5  # [rad or m] what a spline sampled between TOPP-RA's grid points may stray from its velocities
# Share of a limit that rates derived from positions and times may pass it by: between TOPP-RA's grid points the
# timed spline's curvature asks a few per cent more. A plan run c times faster passes velocity limits by c and
# acceleration limits by c^2.
DERIVED_TOL = 0.05


class StepReason(NamedTuple):
    """A reason and the step (1-based) it belongs to; step 0 is the scene itself."""

    step: int
    reason: Reason

    def text(self) -> str:
        return f"step {self.step}: {self.reason.message.strip()}"


@dataclass
class PlanVerdict:
    """Whether the plan may run on the scene: valid (every step passes) and successful (the task is done)."""

    valid: bool
    success: bool
    reasons: list[StepReason] = field(default_factory=list)
    steps_checked: int = 0
    sim_time_s: float = 0.0  # simulated time of the executed steps [s]
    physics_s: float = 0.0  # wall time of their physics [s]
    time_s: float = 0.0  # wall time of the whole check [s]
    unmet: list[str] = field(default_factory=list)  # a valid plan that fails: what the success rule finds wrong

    @property
    def ok(self) -> bool:
        return self.valid and self.success

    def summary(self) -> str:
        if self.ok:
            return f"valid: {self.steps_checked} steps, the task succeeds"
        return "; ".join(r.text() for r in self.reasons) or \
            "the task is not complete after the last step: " + "; ".join(self.unmet)


def _joint(twin: Twin, j: int) -> tuple[str, str]:
    """The robot that owns column j, and the joint's name."""
    return next(a for a, sl in twin.slices.items() if sl.start <= j < sl.stop), twin.joint_names[j]


def _over(excess: np.ndarray) -> tuple[int, int] | None:
    """The first (point, joint) where `excess` > 0, or None."""
    bad = np.nonzero(excess > 0)
    return (int(bad[0][0]), int(bad[1][0])) if len(bad[0]) else None


def _rate_reasons(cell: Cell, traj: Trajectory) -> list[Reason]:
    """Speeds and accelerations as the positions and times say them, whatever the plan states: the mean velocity
    of every interval within the limit, and the change of the mean velocity between two intervals within what
    the acceleration limit allows over both (both necessary for any motion through the points that keeps the
    limits). Stated velocities must agree with the positions: over an interval h, |q''| <= A bounds how far
    q moves from what the trapezoid of its end velocities says by A h^2 / 4, and how far they differ by A h."""
    twin = cell.twin
    vmax, amax = twin.vmax * (1 + DERIVED_TOL) + LIMIT_TOL, twin.amax * (1 + DERIVED_TOL) + LIMIT_TOL
    h = np.diff(traj.t)[:, None]
    dq = np.diff(traj.q, axis=0)
    v = dq / h
    rounding = (2 * RESOLUTION + np.abs(v) * 2 * RESOLUTION) / h  # of positions and times as plans carry them
    hit = _over(np.abs(v) - vmax - rounding)
    if hit is not None:
        (i, j), (agent, name) = hit, _joint(twin, hit[1])
        return [Reason("limits", f"Velocity limit failed: {agent}'s {name} moves {abs(v[i, j]):.3f}/s between "
                                 f"points {i} and {i + 1} ({dq[i, j]:+.4f} in {h[i, 0]:.4f} s), its limit is "
                                 f"{twin.vmax[j]:.3f}/s", agent, "Trajectory")]
    span = h[1:] + h[:-1]
    hit = _over(np.abs(np.diff(v, axis=0)) - amax * span - rounding[1:] - rounding[:-1])
    if hit is not None:
        (i, j), (agent, name) = hit, _joint(twin, hit[1])
        return [Reason("limits", f"Acceleration limit failed: {agent}'s {name} changes speed from "
                                 f"{v[i, j]:.3f}/s to {v[i + 1, j]:.3f}/s around point {i + 1} in "
                                 f"{h[i, 0] + h[i + 1, 0]:.4f} s, more than its limit {twin.amax[j]:.3f}/s^2 "
                                 "allows", agent, "Trajectory")]
    if traj.qd is None:
        return []
    qd = traj.qd
    slack = amax * h**2 / 4 + 2 * RESOLUTION + (np.abs(qd[1:]) + np.abs(qd[:-1])) * RESOLUTION + RATE_SLACK
    drift = np.abs(dq - (qd[1:] + qd[:-1]) / 2 * h)
    hit = _over(drift - slack)
    if hit is None:
        hit = _over(np.abs(np.diff(qd, axis=0)) - amax * h - 2 * RESOLUTION - RATE_SLACK)
    if hit is not None:
        (i, j), (agent, name) = hit, _joint(twin, hit[1])
        said = (qd[i, j] + qd[i + 1, j]) / 2 * h[i, 0]
        return [Reason("limits", f"Velocities do not match positions: {agent}'s {name} moves {dq[i, j]:+.4f} "
                                 f"between points {i} and {i + 1} in {h[i, 0]:.4f} s, its stated velocities "
                                 f"{qd[i, j]:.3f}/s and {qd[i + 1, j]:.3f}/s say {said:+.4f}", agent, "Trajectory")]
    return []


def _trajectory_reasons(cell: Cell, traj: Trajectory) -> list[Reason]:
    twin = cell.twin
    if list(traj.joint_names) != list(twin.joint_names):
        return [Reason("start", f"Trajectory joints {list(traj.joint_names)[:3]}... are not this cell's "
                                f"({', '.join(twin.joint_names[:3])}, ...)", where="Trajectory")]
    if len(traj.t) < 2 or traj.q.shape != (len(traj.t), len(twin.joint_names)):
        return [Reason("start", "A trajectory needs at least two points, each with one position per joint",
                       where="Trajectory")]
    still = np.flatnonzero(np.diff(traj.t) <= 0)
    if len(still):
        i = int(still[0])
        return [Reason("start", f"Trajectory times must increase strictly: point {i + 1} is at {traj.t[i + 1]:.6f} s, "
                                f"point {i} at {traj.t[i]:.6f} s", where="Trajectory")]
    out = []
    error = np.abs(traj.q[0] - twin.q())
    if np.max(error) > START_TOL:
        j = int(np.argmax(error))
        agent, name = _joint(twin, j)
        out.append(Reason("start", f"Start state failed: {agent}'s {name} starts at "
                                   f"{traj.q[0][j]:.3f}, the robot is at {twin.q()[j]:.3f}", agent, "Trajectory"))
    low, high = traj.q < twin.lo - LIMIT_TOL - RESOLUTION, traj.q > twin.hi + LIMIT_TOL + RESOLUTION
    if np.any(low | high):
        i, j = (int(v[0]) for v in np.nonzero(low | high))
        agent, name = _joint(twin, j)
        out.append(Reason("limits", f"Joint limits failed: {agent}'s {name} reaches "
                                    f"{traj.q[i][j]:.3f} at point {i}, its range is {twin.lo[j]:.3f} .. "
                                    f"{twin.hi[j]:.3f}", agent, "Trajectory"))
    for values, limits, what, unit in ((traj.qd, twin.vmax, "Velocity", "/s"), (traj.qdd, twin.amax, "Acceleration",
                                                                              "/s^2")):
        if values is None:
            continue
        over = np.abs(values) > limits * (1 + RATE_TOL) + LIMIT_TOL
        if np.any(over):
            i, j = (int(v[0]) for v in np.nonzero(over))
            agent, name = _joint(twin, j)
            out.append(Reason("limits", f"{what} limit failed: {agent}'s {name} reaches "
                                        f"{values[i][j]:.3f}{unit} at point {i}, its limit is {limits[j]:.3f}{unit}",
                              agent, "Trajectory"))
    return out or _rate_reasons(cell, traj)


def _event_reasons(step: Step, traj: Trajectory) -> list[Reason]:
    """Grasps and releases only of the object the robot's action names."""
    out = []
    for e in traj.events:
        act = step.actions.get(e.agent)
        if act is None or act.obj != e.obj:
            what = "grasps" if e.grasp else "releases"
            out.append(Reason("rule", f"{e.agent} {what} {e.obj}, which its action does not handle", e.agent,
                              obj=e.obj))
    return out


def _collision_reason(cell: Cell, pairs: list[tuple[str, str]], held: dict[str, Held], where: str) -> Reason:
    """The contacts, with the robot to blame (a link of it, or what it carries) and the object it hit."""
    carrier = {h.obj: a for a, h in held.items()}
    agent = obj = None
    for x, y in pairs:
        for a, b in ((x, y), (y, x)):
            culprit = a if a in cell.twin.robots else carrier.get(a)
            if culprit is not None and agent is None:
                agent, obj = culprit, b if b in cell.twin.objects else None
    notes = "".join(f" ({o} carried by {a})" for o, a in sorted(carrier.items())
                    if any(o in pair for pair in pairs))
    return Reason("collision", "Collision detected: collided object pairs: "
                  + ", ".join(f"{x}-{y}" for x, y in pairs) + notes, agent, where, obj)


def _collision_reasons(cell: Cell, traj: Trajectory) -> list[Reason]:
    """Dense collision check without margin, between events: an object is carried from its grasp to its
    release, may touch its gripper from the segment that ends in its grasp, and after its release."""
    checker = cell.checker
    checker.sync()
    held: dict[str, Held] = dict(checker.held)
    released: dict[str, set[str]] = {}
    cuts = sorted({e.index for e in traj.events} | {len(traj.t) - 1})
    start = 0
    for end in cuts:
        ending = [e for e in traj.events if e.index == end]
        grasping = {a: set(objs) for a, objs in released.items()}
        for e in ending:
            if e.grasp:
                grasping.setdefault(e.agent, set()).add(e.obj)
        allowed = checker.allowed(held, grasping)
        path = traj.q[start:end + 1]
        hit = first_collision(checker, path, allowed, 0.0, held, DENSE_STEP)
        if hit is not None:
            pairs = checker.collisions(densify(path, DENSE_STEP)[hit], allowed, 0.0, held)
            return [_collision_reason(cell, pairs, held, f"Trajectory points {start}-{end}")]
        checker.set_configuration(traj.q[end], held)
        for e in ending:
            if e.grasp:
                held[e.agent] = checker.hold(e.agent, e.obj)
            elif e.agent in held:
                oh = cell.twin.objects[e.obj]
                checker.place(e.obj, checker.data.qpos[oh.qadr:oh.qadr + 3].copy(),
                              checker.data.qpos[oh.qadr + 3:oh.qadr + 7].copy())
                released.setdefault(e.agent, set()).add(e.obj)
                held.pop(e.agent)
        start = end
    return []


def check_step(cell: Cell, step: Step) -> tuple[list[Reason], ExecutionTrace | None]:
    """Every check of one stored step from the twin's current state, then the step in physics (left where
    it ends). Returns the reasons (empty: valid) and the physics trace (None: not executed)."""
    traj = step.trajectory
    if traj is None:
        return [Reason("start", "The step has no trajectory", where="Trajectory")], None
    state = cell.twin.state()
    reasons = rule_reasons(cell.family, state, step) + _event_reasons(step, traj)
    reasons = reasons or _trajectory_reasons(cell, traj)
    reasons = reasons or _collision_reasons(cell, traj)
    if reasons:
        return reasons, None
    trace = execute(cell.twin, traj)
    return trace.faults, trace


def validate_plan(cell: Cell, spec: TaskSpec, plan: Plan) -> PlanVerdict:
    """Reset the cell to `spec` and check `plan` step by step, stopping at the first failing step."""
    t0 = time.perf_counter()
    settling = cell.reset(spec)
    verdict = PlanVerdict(True, False)
    if settling.refusal is not None:
        verdict.valid = False
        verdict.reasons.append(StepReason(0, Reason("scene", settling.refusal, where="Scene")))
    for i, step in enumerate(plan.steps if verdict.valid else ()):
        reasons, trace = check_step(cell, step)
        if trace is not None:
            verdict.sim_time_s += trace.sim_time_s
            verdict.physics_s += trace.wall_s
        verdict.steps_checked = i + 1
        if reasons:
            verdict.valid = False
            verdict.reasons += [StepReason(i + 1, r) for r in reasons]
            break
    verdict.success = verdict.valid and cell.family.success(cell.twin.state())
    if verdict.valid and not verdict.success:
        verdict.unmet = cell.family.unmet(cell.twin.state())
    verdict.time_s = time.perf_counter() - t0
    return verdict
