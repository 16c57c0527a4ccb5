"""Plans as the API carries them (each robot's action as text, the trajectory as points) read back into the
twin's plan model, so a plan a controller holds can be checked exactly as it is."""

from __future__ import annotations

from typing import Any

import numpy as np

from sim.families.family import Family
from sim.plan import Plan, Step, Trajectory, public_step
from sim.reasons import Reason
from sim.validate import PlanVerdict, StepReason
from worker.llm.parser import ParseFailure, parse_reply


def plan_from_public(family: Family, steps: list[dict[str, Any]]) -> Plan | StepReason:
    """The plan, or the first step whose actions do not read in the family's grammar."""
    out = []
    for i, raw in enumerate(steps):
        lines = "\n".join(f"NAME {agent} ACTION {text}" for agent, text in raw["actions"].items())
        parsed = parse_reply(family, "EXECUTE\n" + lines)
        if isinstance(parsed, ParseFailure):
            return StepReason(i + 1, Reason("parse", parsed.reason, where="Actions"))
        traj = raw.get("trajectory")
        if traj is not None:
            try:
                parsed.trajectory = Trajectory.from_dict({**traj, "phases": []})
            except ValueError:
                return StepReason(i + 1, Reason("parse", "every trajectory point needs one q (and qd, qdd if given) "
                                                "per joint name", where="Trajectory"))
            if any(e.index >= len(traj["points"]) for e in parsed.trajectory.events):
                return StepReason(i + 1, Reason("parse", "a grasp event points past the trajectory's end",
                                                where="Trajectory"))
        parsed.waypoints = {a: [tuple(p) for p in pts] for a, pts in raw.get("waypoints", {}).items()}
        out.append(Step(parsed.actions, parsed.waypoints, parsed.trajectory))
    return Plan(out)


def as_served(family: Family, plan: Plan) -> Plan | StepReason:
    """The plan read back from the form the service serves it in (sim.plan.public_step): what a controller
    will hold, and so what the engine validates."""
    return plan_from_public(family, [public_step(st) for st in plan.to_dict()["steps"]])


def _same_trajectory(a: Trajectory | None, b: Trajectory | None) -> bool:
    if a is None or b is None:
        return a is b
    rates = [(x, y) for x, y in ((a.qd, b.qd), (a.qdd, b.qdd))]
    return (a.joint_names == b.joint_names and a.events == b.events and np.array_equal(a.t, b.t)
            and np.array_equal(a.q, b.q) and all((x is None and y is None) or (x is not None and y is not None
                                                  and np.array_equal(x, y)) for x, y in rates))


def unreadable(family: Family, plan: Plan) -> StepReason | None:
    """The first step whose public form does not read back as the step that ran (its actions as written, its
    trajectory as carried), or None: what is served is then exactly what was executed and checked."""
    back = as_served(family, plan)
    if isinstance(back, StepReason):
        return back
    for i, (ran, read) in enumerate(zip(plan.steps, back.steps, strict=True), 1):
        if ran.actions != read.actions or not _same_trajectory(ran.trajectory, read.trajectory):
            return StepReason(i, Reason("parse", "the step's public form reads back as another step: "
                                        f"{'; '.join(read.lines())}", where="Actions"))
    return None


def verdict_public(verdict: PlanVerdict) -> dict[str, Any]:
    """The verdict as the API's ValidationPublic fields."""
    return {"valid": verdict.valid, "success": verdict.success, "steps_checked": verdict.steps_checked,
            "sim_time_s": round(verdict.sim_time_s, 4), "unmet": verdict.unmet,
            "reasons": [{"step": r.step, "kind": r.reason.kind, "robot": r.reason.agent, "object": r.reason.obj,
                         "where": r.reason.where, "message": r.reason.message.strip()} for r in verdict.reasons]}
