"""From one step of actions to one validated joint trajectory for all robots: rules, reach and evenness,
then per phase IK (goal and waypoints, held objects carried), collision checks and OMPL motion planning.

Each phase is planned from the state the previous phase leaves, so a PLACE is checked with the object in hand.
Nothing moves in physics here."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np

from sim.collision import CollisionChecker, Held
from sim.families.family import Phase
from sim.geometry import slerp
from sim.ik import IKStatus, solve_ik
from sim.motion import DENSE_STEP, first_collision, plan_motion
from sim.plan import WAIT, Action, GraspEvent, PhaseMark, Point, Step, Trajectory
from sim.reasons import Reason, evenness_reasons, fmt, reach_reasons, rule_reasons
from sim.timing import Timed, chain, constant_timing, time_path
from sim.twin import Twin


class Guide(Protocol):
    """What a reference plan tells the step planner about phase k (the S-Planner's two modes)."""

    def vias(self, k: int) -> list[np.ndarray] | None:
        """Via configurations for the phase (key sampling points), replacing the PATH's IK; None: none."""

    def reuse(self, k: int, q_start: np.ndarray, q_goal: np.ndarray,
              goals: dict[str, tuple[float, ...]]) -> np.ndarray | None:
        """A stored joint path to reuse for the phase when its goal has not moved; None: plan it."""

    def ik_seed(self, k: int) -> np.ndarray | None:
        """Where the reference's robots stood at the end of phase k: IK starts there, so a goal that barely
        moved gets the reference's configuration back (and its path can be reused); None: from where they are."""


@dataclass
class StepPlan:
    reasons: list[Reason]
    trajectory: Trajectory | None = None
    waypoints: dict[str, list[Point]] = field(default_factory=dict)
    ik_s: float = 0.0
    motion_s: float = 0.0
    reused_phases: int = 0
    planned_phases: int = 0

    @property
    def ok(self) -> bool:
        return not self.reasons and self.trajectory is not None


def _ee_poses(checker: CollisionChecker, q: np.ndarray, held: dict[str, Held]) -> dict[str, tuple]:
    checker.set_configuration(q, held)
    d = checker.data
    out = {}
    for agent, r in checker.twin.robots.items():
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, d.site_xmat[r.ee_site])
        out[agent] = (d.site_xpos[r.ee_site].copy(), quat)
    return out


def _timed(twin: Twin, checker: CollisionChecker, path: np.ndarray, allowed: np.ndarray, held: dict[str, Held],
           timing: str) -> Timed:
    """The phase's path in time. The optimal timing's spline may round a corner of the checked path by up to a
    centimetre: where that touches anything, the path is timed along its exact segments instead."""
    if timing == "constant":
        return constant_timing(path)
    timed = time_path(path, twin.vlim, twin.alim, twin.lo, twin.hi)
    if first_collision(checker, timed.q, allowed, 0.0, held, DENSE_STEP) is not None:
        timed = time_path(path, twin.vlim, twin.alim, twin.lo, twin.hi, exact=True)
    return timed


def plan_step(twin: Twin, checker: CollisionChecker, step: Step, rng: np.random.Generator,
              budget_s: float = 3.0, planner: str = "rrtconnect", guide: Guide | None = None,
              timing: str = "optimal") -> StepPlan:
    """Validate and motion-plan `step` from the twin's current state; a `guide` lends a reference's motions.
    `timing`: "optimal" (time-optimal within each joint's limits, sim/timing.py) or "constant" (the former
    0.5 rad/s per segment, kept for benchmarks)."""
    family = twin.family
    state = twin.state()
    reasons = rule_reasons(family, state, step)
    if reasons:
        return StepPlan(reasons)
    actions = {a.name: step.actions.get(a.name, Action(WAIT)) for a in family.agents}
    phases = {a: family.expand(state, a, act) for a, act in actions.items()}
    reasons = reach_reasons(family, phases)
    if not reasons and family.path_mode:
        reasons = evenness_reasons(family, state, phases)
    if reasons:
        return StepPlan(reasons)

    checker.sync()
    held = dict(checker.held)
    q = np.clip(twin.q(), twin.lo, twin.hi)  # physics may leave a joint a hair past its limit; plans keep them
    pieces: list[Timed] = []
    events: list[GraspEvent] = []
    waypoints: dict[str, list[Point]] = {a: [] for a in actions}
    ik_s = motion_s = 0.0
    marks: list[PhaseMark] = []
    reused = planned = 0
    released: dict[str, set[str]] = {}  # an object just let go still touches the gripper as it leaves
    for k in range(max(len(p) for p in phases.values())):
        cur = {a: plist[k] if k < len(plist) else Phase() for a, plist in phases.items()}
        grasping = {a: set(objs) for a, objs in released.items()}
        for a, p in cur.items():
            if p.grasp:
                grasping.setdefault(a, set()).add(p.grasp)
        allowed = checker.allowed(held, grasping)
        guided = guide.vias(k) if guide is not None else None
        t0 = time.perf_counter()
        result = _phase_goals(checker, cur, q, held, allowed, rng, skip_waypoints=guided is not None,
                              seed=guide.ik_seed(k) if guide is not None else None)
        ik_s += time.perf_counter() - t0
        if isinstance(result, Reason):
            return StepPlan([result], ik_s=ik_s)
        vias, wps = result
        q_goal = vias[-1]
        if guided is not None:
            vias = [v for v in guided if checker.is_free(v, allowed, 0.0, held)] + [q_goal]
        for a, pts in wps.items():
            waypoints[a].extend(pts)
        goals = {a: tuple(np.concatenate(pose)) for a, pose in _ee_poses(checker, q_goal, held).items()
                 if cur[a].target is not None}
        t0 = time.perf_counter()
        path = guide.reuse(k, q, q_goal, goals) if guide is not None else None
        if path is not None and _clear(checker, path, allowed, held):
            reused += 1
        else:
            motion = plan_motion(checker, q, vias, allowed, held, budget_s, planner, rng=rng)
            if not motion or motion.path is None:  # an EXACT motion carries its path
                motion_s += time.perf_counter() - t0
                pairs = ", ".join(f"{x}-{y}" for x, y in motion.collisions)
                msg = f"Motion planning failed: {motion.status.value}"
                if pairs:
                    msg += f", collided object pairs: {pairs}"
                return StepPlan([Reason("motion", msg, where=f"Phase {k + 1}")], ik_s=ik_s, motion_s=motion_s)
            path = motion.path
            planned += 1
        pieces.append(_timed(twin, checker, path, allowed, held, timing))
        motion_s += time.perf_counter() - t0
        index = sum(len(p.t) for p in pieces) - len(pieces)  # each phase's first point is the last one's end
        marks.append(PhaseMark(index, goals))
        checker.set_configuration(q_goal, held)
        for a, p in cur.items():
            if p.grasp:
                held[a] = checker.hold(a, p.grasp)
                events.append(GraspEvent(index, a, p.grasp, True))
            if p.release and a in held:
                oh = twin.objects[held[a].obj]
                checker.place(held[a].obj, checker.data.qpos[oh.qadr:oh.qadr + 3].copy(),
                              checker.data.qpos[oh.qadr + 3:oh.qadr + 7].copy())
                released.setdefault(a, set()).add(held[a].obj)
                events.append(GraspEvent(index, a, held.pop(a).obj, False))
        q = q_goal
    timed = chain(pieces or [time_path(q[None, :], twin.vlim, twin.alim, twin.lo, twin.hi)])  # no phase: at rest
    traj = Trajectory(list(twin.joint_names), timed.t, timed.q, events, marks, timed.qd, timed.qdd)
    return StepPlan([], traj, waypoints, ik_s, motion_s, reused, planned)


def _clear(checker: CollisionChecker, path: np.ndarray, allowed: np.ndarray, held: dict[str, Held]) -> bool:
    """A stored path is reused only with the clearance a planned one keeps (the margin, where its ends allow
    it: physics tracks a path within millimetres, and a graze shoves), and densely collision-free."""
    ends_clear = all(checker.is_free(q, allowed, None, held) for q in (path[0], path[-1]))
    margin = checker.margin if ends_clear else 0.0
    return first_collision(checker, path, allowed, margin, held, DENSE_STEP) is None


def _phase_goals(checker: CollisionChecker, cur: dict[str, Phase], q: np.ndarray, held: dict[str, Held],
                 allowed: np.ndarray, rng: np.random.Generator, skip_waypoints: bool = False,
                 seed: np.ndarray | None = None) -> tuple[list[np.ndarray], dict] | Reason:
    """IK for every robot's goal and waypoints of one phase, each goal's first from `seed` where given; returns
    the via configurations or a Reason."""
    twin = checker.twin
    start = _ee_poses(checker, q, held)
    q_goal = q.copy()
    goal_quat: dict[str, np.ndarray] = {}
    for a, p in cur.items():
        sl = twin.slices[a]
        if p.home:
            q_goal[sl] = twin.robots[a].home
        elif p.target is not None:
            quats = [np.array(x) for x in p.target.quats] if p.target.quats else [start[a][1]]
            context = q_goal.copy()
            if seed is not None:
                context[sl] = seed[sl]
            res = solve_ik(checker, a, np.array(p.target.position), quats, context, allowed, rng, held)
            if res.status is IKStatus.FAILED or res.q is None:  # only a failed IK has no configuration
                return Reason("ik", f"IK failed: on {a} {fmt(p.target.position)}; ", a)
            q_goal = res.q
            goal_quat[a] = quats[res.quat_index]
    where = "Goal Step " + "; ".join(f"{a} {fmt(p.target.position)}" for a, p in cur.items() if p.target)
    pairs = checker.collisions(q_goal, allowed, 0.0, held)
    if pairs:
        return Reason("collision", "Collision detected: collided object pairs: "
                      + ", ".join(f"{x}-{y}" for x, y in pairs), where=where)
    n_wp = 0 if skip_waypoints else max((len(p.waypoints) for p in cur.values()), default=0)
    vias: list[np.ndarray] = []
    wps: dict[str, list[Point]] = {a: list(p.waypoints) for a, p in cur.items() if p.waypoints}
    q_wp = q.copy()
    for j in range(n_wp):
        for a, p in cur.items():
            if j >= len(p.waypoints):
                continue
            quat = slerp(start[a][1], goal_quat.get(a, start[a][1]), (j + 1) / (len(p.waypoints) + 1))
            res = solve_ik(checker, a, np.array(p.waypoints[j]), [quat], q_wp, allowed, rng, held)
            if res.status is IKStatus.FAILED or res.q is None:  # only a failed IK has no configuration
                return Reason("ik", f"IK failed: on {a} {fmt(p.waypoints[j])}; ", a,
                              where=f"Waypoint Step {j + 1}")
            q_wp = res.q
        pairs = checker.collisions(q_wp, allowed, 0.0, held)
        if pairs:
            return Reason("collision", "Collision detected: collided object pairs: "
                          + ", ".join(f"{x}-{y}" for x, y in pairs),
                          where=f"Waypoint Step {j + 1} " + "; ".join(
                              f"{a} {fmt(p.waypoints[j])}" for a, p in cur.items() if j < len(p.waypoints)))
        vias.append(q_wp.copy())
    vias.append(q_goal)
    return vias, wps
