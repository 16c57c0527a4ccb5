"""Plans as the API carries them (each robot's action as text, the trajectory as points) read back into the
twin's plan model, so a plan a controller holds can be checked exactly as it is."""

from __future__ import annotations

from typing import Any

from sim.families.family import Family
from sim.plan import Plan, Step, Trajectory, public_step
from sim.validate import PlanVerdict, StepReason
from sim.validation import Reason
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


def verdict_public(verdict: PlanVerdict) -> dict[str, Any]:
    """The verdict as the API's ValidationPublic fields."""
    return {"valid": verdict.valid, "success": verdict.success, "steps_checked": verdict.steps_checked,
            "sim_time_s": round(verdict.sim_time_s, 4),
            "reasons": [{"step": r.step, "kind": r.reason.kind, "robot": r.reason.agent, "object": r.reason.obj,
                         "where": r.reason.where, "message": r.reason.message.strip()} for r in verdict.reasons]}
