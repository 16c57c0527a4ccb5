"""Execution of a planned trajectory in MuJoCo physics: position control along the joint path, welds
switched on at grasps and off at releases. It plans nothing; it returns a trace, with the faults physics showed:
a weld the twin refused (the gripper was not at the object) or an object nobody handles pushed out of place."""

from __future__ import annotations

import time
from collections.abc import Collection
from dataclasses import dataclass, field

import mujoco
import numpy as np

from sim.families.bodies import CableEnd
from sim.plan import Trajectory
from sim.reasons import Reason
from sim.twin import GRIPPER_CLOSED, GRIPPER_OPEN, Twin

HOLD_TOL = 0.003  # [rad] tracking error under which a robot counts as arrived
MAX_HOLD_S = 1.0  # [s] longest wait for arrival before a grasp or at the end
STEADY_SPEED = 0.005  # [rad/s, m/s] robots slower than this have stopped: waiting longer brings them no closer
GRASP_SETTLE_S = 0.15  # [s] after a weld goes on
RELEASE_SETTLE_S = 0.4  # [s] after a weld goes off, at most, for the object to drop and rest
RELEASE_MIN_S = 0.1  # [s] after a weld goes off, at least (then until the object rests)
SHOVE_TOL = 0.01  # [m] an object no robot handles in a step may move this far in it
WATCH_EVERY = 10  # physics steps between two looks at the unhandled objects


@dataclass
class ExecutionTrace:
    sim_time_s: float  # simulated time
    physics_steps: int
    max_tracking_error: float  # [rad] worst joint error seen at a grasp, a release or the trajectory's end
    faults: list[Reason] = field(default_factory=list)  # execution stopped at the first
    wall_s: float = 0.0  # wall time the physics took [s]


class _Watch:
    """The objects no robot handles in this step: where they were when it began, and who touched them since. A
    shove is an object moved by more than SHOVE_TOL after something pushing touched it: a robot, what a robot
    carries or handles in the step, or an object shoved before it. An object only settling (a cube a release
    dropped, sliding on) moves by itself, and is no shove."""

    def __init__(self, twin: Twin, traj: Trajectory) -> None:
        handled = {e.obj for e in traj.events} | {o for o in twin.held.values() if o}
        handled |= {b.cable for b in twin.family.bodies if isinstance(b, CableEnd) and b.name in handled and b.cable}
        self.twin = twin
        m = twin.model
        self.names = [n for n in twin.objects if n not in handled]
        self.bodies = np.array([twin.objects[n].body for n in self.names], dtype=int)
        self.start = twin.data.xpos[self.bodies].copy()
        self.index = np.full(m.nbody, -1)  # body -> its unhandled object's index
        self.index[self.bodies] = np.arange(len(self.bodies))
        robot_bodies = [b for r in twin.robots.values() for b in r.bodies]
        self.pushes = np.zeros(m.nbody, dtype=bool)  # bodies that shove what they touch
        self.pushes[robot_bodies] = True
        self.pushes[[twin.objects[o].body for o in handled]] = True
        self.pusher = np.full(len(self.bodies), -1)  # per unhandled object: the first pushing body it touched
        # A held tool moves the objects the family lets it touch (Family.tool_contacts) without shoving them.
        self.tool_touch = np.zeros((len(self.bodies), m.nbody), dtype=bool)
        for tool, objs in twin.family.tool_contacts.items():
            if tool in twin.held.values():
                rows = [i for i, n in enumerate(self.names) if n in objs]
                self.tool_touch[rows, twin.objects[tool].body] = True

    def _touches(self) -> None:
        d = self.twin.data
        if not d.ncon or not len(self.bodies):
            return
        body = self.twin.model.geom_bodyid[d.contact.geom[:d.ncon]]  # (ncon, 2)
        for a, b in ((0, 1), (1, 0)):
            i = self.index[body[:, a]]
            hit = (i >= 0) & self.pushes[body[:, b]]
            hit[hit] &= ~self.tool_touch[i[hit], body[hit, b]]
            for i, pusher in zip(self.index[body[hit, a]], body[hit, b], strict=True):
                if self.pusher[i] < 0:
                    self.pusher[i] = pusher
                    self.pushes[self.bodies[i]] = True  # a shoved object shoves on

    def shoved(self) -> Reason | None:
        if not len(self.bodies):
            return None
        self._touches()
        moved = np.linalg.norm(self.twin.data.xpos[self.bodies] - self.start, axis=1)
        moved[self.pusher < 0] = 0.0
        i = int(np.argmax(moved))
        if moved[i] < SHOVE_TOL:
            return None
        obj = self.names[i]
        agent, who = self._blame(int(self.pusher[i]))
        return Reason("physics", f"Physics check failed: {obj} was pushed {moved[i]:.3f} m by {who}; an object no "
                                 f"robot handles in a step may move at most {SHOVE_TOL:g} m", agent, "Execution", obj)

    def _blame(self, body: int) -> tuple[str | None, str]:
        """The robot to blame for a pushing body, and how to say it."""
        twin = self.twin
        name = twin.entity_name(body)
        if name in twin.robots:
            return name, name
        carrier = next((a for a, o in twin.held.items() if o == name), None)
        if carrier is not None:
            return carrier, f"{carrier} (carrying {name})"
        return None, name


def _set_points(twin: Twin, traj: Trajectory, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The servo set point of every physics step of the trajectory, and the step by which each point is
    reached: the trajectory there (cubic Hermite on positions and velocities, or linear where it has no
    velocities), leading by the servo's lag times the velocity (feed-forward), so the joints follow the
    trajectory itself. Computed at once, so following a trajectory costs physics and nothing per point."""
    h = np.diff(traj.t)
    n = np.maximum(1, np.round(h / dt).astype(int))
    reach = np.concatenate([[0], np.cumsum(n)])
    seg = np.repeat(np.arange(len(h)), n)  # the segment each physics step is in
    s = ((np.arange(reach[-1]) - reach[seg] + 1) / n[seg])[:, None]
    a, b = traj.q[seg], traj.q[seg + 1]
    if traj.qd is None:
        return a + (b - a) * s + twin.servo_lead * (b - a) / (n[seg, None] * dt), reach
    hs = np.maximum(h[seg], 1e-9)[:, None]
    va, vb = traj.qd[seg] * hs, traj.qd[seg + 1] * hs
    q = (2 * s**3 - 3 * s**2 + 1) * a + (s**3 - 2 * s**2 + s) * va + (-2 * s**3 + 3 * s**2) * b + (s**3 - s**2) * vb
    qd = ((6 * s**2 - 6 * s) * a + (3 * s**2 - 4 * s + 1) * va + (-6 * s**2 + 6 * s) * b + (3 * s**2 - 2 * s) * vb) / hs
    qd[h[seg] <= 0] = 0.0
    return q + twin.servo_lead * qd, reach


def _advance(twin: Twin, ctrl: np.ndarray | None, n: int | None = None, watch: _Watch | None = None
             ) -> tuple[int, Reason | None]:
    m, d = twin.model, twin.data
    if n is None:
        if ctrl is None:
            raise TypeError("_advance needs the set points or a step count")
        n = len(ctrl)
    for k in range(n):
        if ctrl is not None:
            d.ctrl[twin.ctrl_ids] = ctrl[k]
        mujoco.mj_step(m, d)
        if (k + 1) % WATCH_EVERY == 0:
            twin.on_time()
            if watch is not None and (fault := watch.shoved()) is not None:
                return k + 1, fault
    return n, None


def _hold(twin: Twin, q_target: np.ndarray, max_s: float, watch: _Watch, min_s: float = 0.0,
          still: Collection[str] = ()) -> tuple[int, Reason | None]:
    """Hold the set point until the robots have arrived (or stopped short, as a servo carrying a load does) and
    the objects `still` rest, at least `min_s`."""
    m, d = twin.model, twin.data
    d.ctrl[twin.ctrl_ids] = q_target
    steps = 0
    max_steps = int(max_s / m.opt.timestep)
    min_steps = int(min_s / m.opt.timestep)
    while steps < max_steps:
        n, fault = _advance(twin, None, WATCH_EVERY, watch)
        steps += n
        if fault is not None:
            return steps, fault
        arrived = (np.max(np.abs(d.qpos[twin.qadr] - q_target)) < HOLD_TOL
                   or np.max(np.abs(d.qvel[twin.dofadr])) < STEADY_SPEED)
        if steps >= min_steps and arrived and not (still and twin.moving(still)):
            break
    return steps, None


def execute(twin: Twin, traj: Trajectory) -> ExecutionTrace:
    """Follow `traj` with the position actuators, interpolating ctrl every physics step; stop at the first
    fault (the caller restores the twin to where the step began)."""
    m, d = twin.model, twin.data
    dt = m.opt.timestep
    t_start, wall_start = d.time, time.perf_counter()
    trace = ExecutionTrace(0.0, 0, 0.0)
    watch = _Watch(twin, traj)
    events: dict[int, list] = {}
    for e in traj.events:
        events.setdefault(e.index, []).append(e)
        if e.grasp:
            twin.ghost(e.obj, True)  # from the start of the approach, as the planner allowed the contact

    def run(steps_fault: tuple[int, Reason | None]) -> bool:
        trace.physics_steps += steps_fault[0]
        if steps_fault[1] is not None:
            trace.faults.append(steps_fault[1])
        return steps_fault[1] is None

    released: set[str] = set()
    ctrl, reach = _set_points(twin, traj, dt)
    done = 0  # physics steps of the trajectory taken
    for i in sorted(set(events) | {len(traj.t) - 1}):
        if reach[i] > done and not run(_advance(twin, ctrl[done:reach[i]], watch=watch)):
            break
        done = reach[i]
        trace.max_tracking_error = max(trace.max_tracking_error,
                                       float(np.max(np.abs(d.qpos[twin.qadr] - traj.q[i]))))
        if i in events:
            if not run(_hold(twin, traj.q[i], MAX_HOLD_S, watch)):
                break
            for e in events[i]:
                r = twin.robots[e.agent]
                if e.grasp:
                    refusal = twin.grasp(e.agent, e.obj)
                    if refusal is not None:
                        trace.faults.append(Reason("grasp", refusal.message(), e.agent, "Execution", e.obj))
                        break
                    if r.gripper is not None:
                        d.ctrl[r.gripper] = GRIPPER_CLOSED
                else:
                    twin.release(e.agent, e.obj)
                    if r.gripper is not None:
                        d.ctrl[r.gripper] = GRIPPER_OPEN
            if trace.faults:
                break
            dropped = [e.obj for e in events[i] if not e.grasp]
            least = GRASP_SETTLE_S if len(dropped) < len(events[i]) else RELEASE_MIN_S
            if not run(_hold(twin, traj.q[i], RELEASE_SETTLE_S if dropped else least, watch, least, dropped)):
                break
            released |= set(dropped)
    if not trace.faults:
        run(_hold(twin, traj.q[-1], MAX_HOLD_S, watch))
    # A released object stays ghosted until the step has taken the gripper away, as the planner let the gripper
    # touch it: made solid between open fingers, it would be jammed and dragged along (an object another robot
    # still holds stays ghosted for that one).
    still_held = set(twin.held.values())
    for obj in released - still_held:
        twin.ghost(obj, False)
    trace.sim_time_s = d.time - t_start
    trace.wall_s = time.perf_counter() - wall_start
    return trace
