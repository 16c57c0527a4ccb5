"""Running steps in the twin: validate and plan a step, execute it in physics, check the family's success.
One step at a time, so a caller (the expert loop here, the engine later) decides what comes next."""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

from sim.collision import CollisionChecker
from sim.execution import ExecutionTrace
from sim.families.family import Family
from sim.fingerprint import fingerprint
from sim.motion import SAFETY_S
from sim.plan import Plan, Step
from sim.reasons import Reason
from sim.seeds import EXPERT, Seeds
from sim.step_planning import Guide, StepPlan, plan_step
from sim.task import TaskSpec
from sim.twin import Settling, Twin
from sim.validate import check_step


@dataclass
class StepOutcome:
    step: Step  # as served once it ran: its actions as written, its trajectory as carried (Step.as_served)
    plan: StepPlan
    trace: ExecutionTrace | None
    sim_s: float = 0.0  # wall time spent in physics [s]
    checks: list[Reason] = field(default_factory=list)  # what the validator's checks refused before physics
    check_s: float = 0.0  # wall time of those checks [s]

    @property
    def reasons(self) -> list[Reason]:
        """Why the step failed: planning, the validator's checks, or what physics showed when it ran."""
        return self.plan.reasons + self.checks + (self.trace.faults if self.trace is not None else [])

    @property
    def ok(self) -> bool:
        return self.plan.ok and not self.reasons


@dataclass
class TaskOutcome:
    success: bool
    plan: Plan
    outcomes: list[StepOutcome] = field(default_factory=list)
    time_s: float = 0.0

    @property
    def reason(self) -> str | None:
        for i, o in enumerate(self.outcomes):
            if o.reasons:
                return f"step {i + 1}: " + " | ".join(r.message.strip() for r in o.reasons)
        return None if self.success else "task not complete"


class Cell:
    """A twin with its collision checker: what a worker keeps loaded between jobs. `timing` is how its steps'
    paths are timed (see plan_step): "optimal" for use, "constant" only to measure the difference."""

    def __init__(self, family: Family, timing: str = "optimal") -> None:
        self.family = family
        self.timing = timing
        self.twin = Twin(family)
        self.checker = CollisionChecker(self.twin)
        # What validation here depends on (sim/fingerprint.py); taken before any reset changes the model's state.
        self.fingerprint = fingerprint(self.twin)

    def reset(self, task: TaskSpec) -> Settling:
        """The twin at the task's initial scene, settled; a given start state is checked for collisions there
        (a robot at home never is, by the families' design)."""
        settling = self.twin.reset(task)
        if not task.start:
            return settling
        self.checker.sync()
        touching = self.checker.collisions(self.twin.data.qpos[self.twin.qadr].copy(), self.checker.allowed())
        return replace(settling, start_collisions=tuple(touching))

    def run_step(self, step: Step, seeds: Seeds, attempts: int = 2, budget_s: float = SAFETY_S,
                 guide: Guide | None = None) -> StepOutcome:
        """Plan the step (retrying motion-planning failures, which are random), then run it as it will be served
        through the validator's own checks and physics (sim.validate.check_step): that run is its validation, so
        a plan made of steps that passed replays from the initial scene as it ran. A step that fails leaves the
        twin as it was before the step. Each try plans with its own generator, `seeds.rng(retry)`; `budget_s` is
        the safety net of one motion-planning solve [s]."""
        plan = StepPlan([Reason("motion", "not planned")])
        self.twin.on_time()
        if self.twin.deadline is not None:  # a solve stops at the deadline, not past it
            budget_s = min(budget_s, max(0.05, self.twin.deadline - time.time()))
        for retry in range(attempts):
            plan = plan_step(self.twin, self.checker, step, seeds.rng(retry), budget_s, guide=guide,
                             timing=self.timing)
            if plan.ok or any(r.kind != "motion" for r in plan.reasons):
                break
        self.twin.on_time()
        if not plan.ok:
            return StepOutcome(step, plan, None)
        served = Step(step.actions, plan.waypoints, plan.trajectory).as_served()
        before = self.twin.snapshot()
        t0 = time.perf_counter()
        reasons, trace = check_step(self, served)
        wall = time.perf_counter() - t0
        sim_s = trace.wall_s if trace is not None else 0.0
        if reasons and trace is not None:
            self.twin.restore(before)
        return StepOutcome(served, plan, trace, sim_s, [] if trace is not None else reasons, wall - sim_s)

    def run_expert(self, task: TaskSpec, seed: int, max_steps: int | None = None) -> TaskOutcome:
        """The family's expert policy, closed loop: each step is chosen from the state the last one left; step k
        plans with the generators of Seeds(seed, EXPERT, k)."""
        t0 = time.perf_counter()
        self.reset(task)
        outcome = TaskOutcome(False, Plan())
        for k in range(max_steps or self.family.max_steps):
            state = self.twin.state()
            if self.family.success(state):
                break
            step = self.family.expert_step(state)
            if step is None:
                break
            result = self.run_step(step, Seeds(seed, EXPERT, k))
            outcome.outcomes.append(result)
            if not result.ok:
                break
            outcome.plan.steps.append(result.step)
        outcome.success = self.family.success(self.twin.state())
        outcome.time_s = time.perf_counter() - t0
        return outcome
