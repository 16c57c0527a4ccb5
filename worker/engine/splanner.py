"""The S-Planner (paper, section 3.3): plan the current task from a similar cached one without an LLM. It
inherits the reference's actions step by step; low overlap reuses a phase's motion when its goal moved by at
most eps (else RRT); high overlap takes key sampling points of the reference's valid segment as via-points.
Every step is checked and executed exactly like an LLM's (Cell.run_step: the run is the validation)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from sim.geometry import angle_between
from sim.plan import Action, Step
from sim.reasons import Reason
from sim.runner import Cell
from sim.seeds import SPLANNER, Seeds
from sim.step_planning import Guide
from sim.timing import SPLINE_STEP
from worker.engine.similarity import Segment, replay
from worker.engine.task_model import CachedTask

# [rad] a stored motion is reused only from near where it started and towards near where it ended (the whole
# path is checked again before it is used)
START_TOL, END_TOL = 0.02, 0.2


def pose_change(a: tuple[float, ...], b: tuple[float, ...], rot_weight: float = 0.1) -> float:
    """Translational distance [m] plus `rot_weight` m per radian between two (x, y, z, qw, qx, qy, qz) poses."""
    return math.dist(a[:3], b[:3]) + rot_weight * angle_between(a[3:], b[3:])


EVEN_MARGIN = 0.8  # key points are thinned until the PATH spread is this far below the family's threshold


def key_points(z: np.ndarray, eta: float) -> list[int]:
    """Key sampling points of a path with heights z: the peak, then steps of floor(eta * N) both ways until
    the ends (paper: K = {P_peak} u K_left u K_right)."""
    n = len(z)
    if n == 0:
        return []
    peak = int(np.argmax(z))
    step = max(1, math.floor(eta * n))
    return sorted(set(range(peak, -1, -step)) | set(range(peak, n, step)))


def _thinned(samples: np.ndarray, step: float = SPLINE_STEP) -> np.ndarray:
    """A timed path's samples as vertices at least `step` apart [rad or m, largest joint]: near rest a trajectory's
    samples crowd and jitter, and a path through them would be timed as if it turned back at every one."""
    keep, last = [], None
    for i, q in enumerate(samples):
        if last is None or np.max(np.abs(q - last)) >= step:
            keep.append(i)
            last = q
    return samples[keep]


class LowGuide:
    """Low overlap: reuse a reference phase's joint path when every goal pose moved by at most eps."""

    def __init__(self, ref_step: Step, eps: float) -> None:
        self.traj, self.eps = ref_step.trajectory, eps

    def vias(self, k: int) -> list[np.ndarray] | None:
        return None

    def reuse(self, k: int, q_start: np.ndarray, q_goal: np.ndarray,
              goals: dict[str, tuple[float, ...]]) -> np.ndarray | None:
        if self.traj is None or k >= len(self.traj.phases):
            return None
        ref_goals = self.traj.phases[k].goals
        if set(ref_goals) != set(goals) or any(pose_change(goals[a], ref_goals[a]) > self.eps for a in goals):
            return None
        path = self.traj.q[self.traj.phase_slices()[k]]
        if np.max(np.abs(path[0] - q_start)) > START_TOL or np.max(np.abs(path[-1] - q_goal)) > END_TOL:
            return None
        return np.vstack([q_start[None, :], _thinned(path[1:-1]), q_goal[None, :]])

    def ik_seed(self, k: int) -> np.ndarray | None:
        if self.traj is None or k >= len(self.traj.phases):
            return None
        return self.traj.q[self.traj.phases[k].end]


class HighGuide:
    """High overlap: the key configurations of the reference's valid segment as via-points of phase 0; None:
    none, the step's own PATH guides it."""

    def __init__(self, configs: list[np.ndarray] | None) -> None:
        self.configs = configs

    def vias(self, k: int) -> list[np.ndarray] | None:
        return self.configs if k == 0 else None

    def reuse(self, k: int, q_start: np.ndarray, q_goal: np.ndarray,
              goals: dict[str, tuple[float, ...]]) -> np.ndarray | None:
        return None

    def ik_seed(self, k: int) -> np.ndarray | None:
        return None


@dataclass
class SPlannerRun:
    steps: list[Step] = field(default_factory=list)  # executed, with trajectories
    failed_at: int | None = None  # index of the reference step that failed
    reasons: list[Reason] = field(default_factory=list)
    motion_s: float = 0.0
    sim_s: float = 0.0  # physics wall time [s]
    check_s: float = 0.0  # the validator's checks of the steps before their physics [s]
    time_s: float = 0.0
    reused_phases: int = 0
    planned_phases: int = 0

    @property
    def failure(self) -> str | None:
        if self.failed_at is None:
            return None
        return "\n".join(r.text() for r in self.reasons)


def _high_step(cell: Cell, ref_step: Step, eta: float) -> tuple[Step, HighGuide]:
    """The inherited step with its PATH replaced by the end-effector positions of the key configurations."""
    checker = cell.checker
    checker.sync()
    state = cell.twin.state()
    traj = ref_step.trajectory
    targets = cell.family.subtasks(ref_step, state)
    configs: list[np.ndarray] = []
    if targets and traj is not None:
        seg: Segment = replay(checker, ref_step, targets, dict(checker.held))
        valid = set.intersection(*(set(seg.valid(a).tolist()) for a in targets))
        idx = np.array(sorted(valid), dtype=int)
        chosen: set[int] = set()
        for a in targets:
            if len(idx):
                chosen |= {int(idx[i]) for i in key_points(seg.ee[a][idx, 2], eta)}
        q_now = cell.twin.q()
        # A via-point the validator would refuse (outside a robot's reach box) is no help: leave it out.
        chosen = {i for i in chosen
                  if all(cell.family.agent(a).reaches(seg.ee[a][i]) for a in targets)}
        for i in sorted(chosen):
            config = q_now.copy()  # robots without a PICK or PLACE stay where they are
            for a in targets:
                sl = cell.twin.slices[a]
                config[sl] = seg.q[i][sl]
            configs.append(config)
    held = dict(checker.held)
    paths: dict[str, list] = {a: [] for a in cell.twin.robots}
    for config in configs:
        checker.set_configuration(config, held)
        for a, r in cell.twin.robots.items():
            paths[a].append(tuple(round(float(v), 3) for v in checker.data.site_xpos[r.ee_site]))
    checker.sync()
    path_mode = cell.family.path_mode
    if path_mode and configs:
        keep = _even_subset(cell, state, ref_step, {a: paths[a] for a in targets})
        configs = [configs[i] for i in keep]
        paths = {a: [p[i] for i in keep] for a, p in paths.items()}
    if path_mode and not configs:
        # No key point is left to guide the motion: the reference's action keeps its own PATH, planned through
        # like any PATH (a grammar with PATHs reads no empty one, and a served plan must read as it is).
        return Step(dict(ref_step.actions)), HighGuide(None)
    actions = {a: Action(act.verb, act.obj, act.target, tuple(paths[a]) if path_mode else None)
               for a, act in ref_step.actions.items()}
    return Step(actions), HighGuide(configs)


def _spread(points: list) -> float:
    return float(np.std(np.linalg.norm(np.diff(np.array(points, dtype=float), axis=0), axis=1)))


def _even_subset(cell: Cell, state, ref_step: Step, paths: dict[str, list]) -> list[int]:  # noqa: ANN001
    """Indices of the key points to keep so that every moving robot's PATH passes the family's evenness rule
    (measured as the validator does, from the current end effector to the target): greedily drop the point
    whose removal evens the worst robot's spacing most. Key points of two robots' motions can crowd each other."""
    ends = {}
    for a in paths:
        act = ref_step.actions[a]
        phases = cell.family.expand(state, a, Action(act.verb, act.obj, act.target, tuple(paths[a]) or None))
        target = next((ph.target for ph in phases if ph.waypoints and ph.target is not None), None)
        if target is not None:
            ends[a] = target.position
    limit = EVEN_MARGIN * cell.family.evenness_threshold

    def worst(idx: list[int]) -> float:
        return max((_spread([state.ee[a][0], *[paths[a][i] for i in idx], ends[a]]) for a in ends), default=0.0)

    keep = list(range(len(next(iter(paths.values()), []))))
    while keep and worst(keep) > limit:
        keep = min((keep[:j] + keep[j + 1:] for j in range(len(keep))), key=worst)
    return keep


def run_splanner(cell: Cell, ref: CachedTask, seed: int) -> SPlannerRun:
    """Replay the reference's steps in the cell (reset to the current task by the caller), adapting motions,
    until the task succeeds, the reference runs out, or a step fails (its run is its validation). Reference
    step j plans with the generators of Seeds(seed, SPLANNER, j), `seed` being the task's."""
    family = cell.family
    run = SPlannerRun()
    t0 = time.perf_counter()
    for j, ref_step in enumerate(ref.plan.steps):
        if family.success(cell.twin.state()):
            break
        guide: Guide
        if family.overlap == "high":
            step, guide = _high_step(cell, ref_step, family.memo.eta)
        else:
            step = Step({a: Action(act.verb, act.obj, act.target, act.path) for a, act in ref_step.actions.items()})
            guide = LowGuide(ref_step, family.memo.eps)
        outcome = cell.run_step(step, Seeds(seed, SPLANNER, j), guide=guide)
        run.motion_s += outcome.plan.ik_s + outcome.plan.motion_s
        run.reused_phases += outcome.plan.reused_phases
        run.planned_phases += outcome.plan.planned_phases
        run.sim_s += outcome.sim_s
        run.check_s += outcome.check_s
        if not outcome.ok:
            run.failed_at, run.reasons = j, outcome.reasons
            break
        run.steps.append(outcome.step)
    run.time_s = time.perf_counter() - t0
    return run
