"""The LLM feedback loop: plan a round with the LLM, parse, validate, motion-plan and execute it in the twin,
feeding parse and validation failures back for up to `max_attempts` attempts per round (RoCoBench's runner)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

from sim.plan import Step
from sim.runner import Cell
from sim.seeds import LLM, Seeds
from worker.llm.parser import ParseFailure, parse_reply
from worker.llm.planner import Attempt, Chat, Planner, RoundView
from worker.llm.prompts import RoundRecord, executed_lines, failure_feedback, validation_feedback


@dataclass
class Usage:
    calls: int = 0
    prompt_tokens: int = 0
    completion_tokens: int = 0
    llm_time_s: float = 0.0  # wall time of the calls plus the backend's modelled latency
    modelled_s: float = 0.0  # the modelled part: LLM time that no clock in this process saw go by

    def add(self, attempt: Attempt) -> None:
        for reply in attempt.calls:
            self.calls += 1
            self.prompt_tokens += reply.prompt_tokens
            self.completion_tokens += reply.completion_tokens
            self.llm_time_s += reply.latency_s + reply.modelled_s
            self.modelled_s += reply.modelled_s


@dataclass
class LoopResult:
    steps: list[Step]  # steps executed in this call, as served (StepOutcome.step: with its trajectory)
    usage: Usage
    motion_time_s: float  # IK and motion planning of the executed and rejected attempts [s]
    sim_time_s: float  # physics wall time of executed steps, and of steps physics refused [s]
    rounds: int  # rounds used, those of `executed` included (executed + failed)
    success: bool  # family.success on the final twin state
    last_reasons: list[str] = field(default_factory=list)  # why attempts failed since the last executed step
    last_kinds: list[str] = field(default_factory=list)  # their kinds (Reason.kind; "parse" for a bad reply)
    check_time_s: float = 0.0  # the validator's checks of planned attempts before their physics [s]


def plan_with_llm(cell: Cell, planner: Planner, client: Chat, seed: int, *,
                  executed: Sequence[Step] = (), failure: str | None = None,
                  max_steps: int = 10, max_attempts: int = 5, example: str = "") -> LoopResult:
    """Plan and execute the rest of the task from the twin's current state (never reset here). `executed`
    are the task's steps so far (shown in [History], counted as rounds); `failure` says why the step tried
    after them failed and opens the first round's feedback, so the LLM continues from there. `example` is a
    similar task's plan every prompt shows (prompts.example_block).

    `seed` is the task's: attempt a of round r plans with the generators of Seeds(seed, LLM, r, a), so an extra
    attempt changes no later round's random choices."""
    family = cell.family
    history = [RoundRecord((), executed_lines(s)) for s in executed]
    result = LoopResult([], Usage(), 0.0, 0.0, len(executed), False)
    pending = [failure_feedback(failure)] if failure else []
    failed_plan: tuple[str, ...] = ()
    while result.rounds < max_steps and not family.success(cell.twin.state()):
        result.rounds += 1
        chat: list[str] = []
        feedback, pending = pending, []
        last_plan: tuple[str, ...] = ()
        for attempt_index in range(max_attempts):
            view = RoundView(family, cell.twin.state(), tuple(history), failed_plan, tuple(feedback), tuple(chat),
                             attempt_index, example)
            cell.twin.on_time()
            attempt = planner.attempt(client, view)
            result.usage.add(attempt)
            chat += attempt.transcript
            parsed = parse_reply(family, attempt.reply)
            if isinstance(parsed, ParseFailure):
                feedback.append(planner.parse_feedback(attempt, parsed.reason))
                result.last_reasons, result.last_kinds = [parsed.reason], ["parse"]
                continue
            outcome = cell.run_step(parsed, Seeds(seed, LLM, result.rounds - 1, attempt_index))
            result.motion_time_s += outcome.plan.ik_s + outcome.plan.motion_s
            result.sim_time_s += outcome.sim_s
            result.check_time_s += outcome.check_s
            if outcome.ok:
                result.steps.append(outcome.step)
                result.last_reasons, result.last_kinds = [], []
                history.append(RoundRecord(tuple(chat), executed_lines(outcome.step)))
                break
            feedback.append(validation_feedback(parsed, outcome.reasons))
            result.last_reasons = [r.text() for r in outcome.reasons]
            result.last_kinds = [r.kind for r in outcome.reasons]
            last_plan = tuple(parsed.lines())
        else:
            # The round is consumed (RoCo skips it); the next one is told, and shown the last plan that failed.
            history.append(RoundRecord((), ()))
            failed_plan = last_plan
            continue
        failed_plan = ()
    result.success = family.success(cell.twin.state())
    return result
