"""The stand-in's answer to one prompt: the family's expert step for the scene the prompt describes, made
wrong at the configured rate, worded as the prompt asks. Every random choice comes from a hash of the
stand-in's seed, the request's sampling seed (the task's, sent by the client) and the prompt: one request always
gets one reply, and two tasks whose prompts read alike get independent draws, as they would of a real model."""

from __future__ import annotations

import hashlib
import random
from dataclasses import dataclass

from sim.plan import Step
from worker.standin.answers import central_answer, final_turn, proposal
from worker.standin.config import ErrorModel, StandinConfig
from worker.standin.mistakes import make_mistake, make_poor
from worker.standin.reading import read_prompt


@dataclass(frozen=True)
class Answer:
    text: str
    family: str
    speaker: str | None  # the dialog agent, None for a central plan
    mistake: str | None  # the kind of mistake made, if any
    plan: bool  # the answer holds an EXECUTE plan


def prompt_rng(seed: int, prompt: str, request_seed: int | None = None) -> random.Random:
    salt = "" if request_seed is None else f"{request_seed}\x00"
    digest = hashlib.sha256(f"{seed}\x00{salt}{prompt}".encode()).digest()
    return random.Random(int.from_bytes(digest[:8], "little"))


def respond(prompt: str, config: StandinConfig, request_seed: int | None = None) -> Answer:
    """Raises ValueError when the prompt names no known family or scene."""
    view = read_prompt(prompt)
    family = view.family
    rng = prompt_rng(config.seed, prompt, request_seed)
    step = family.expert_step(view.state) or Step({a.name: family.idle_action(view.state, a.name)
                                                   for a in family.agents})
    errors = config.errors(family)
    if view.check is not None and view.agent is not None:
        return Answer(_check(view.agent, view.check, step, errors.fix_rate, rng), family.name, view.agent, None,
                      False)
    final = view.agent is None or view.replan or view.last_call or view.agent == family.agents[-1].name
    if view.agent is not None and not final:  # not final: a dialog turn of a named robot
        return Answer(proposal(view.agent, step), family.name, view.agent, None, False)
    wrong = rng.random() < wrong_chance(errors, view.attempt, view.specific)
    mistake = None
    if wrong and errors.silent_rate > 0 and rng.random() < errors.silent_rate:
        mistake = make_poor(family, view.state, step, rng, family.standin.silent)
    if wrong and mistake is None:
        mistake = make_mistake(family, view.state, step, rng)
    if not wrong and rng.random() < errors.poor_rate:
        mistake = make_poor(family, view.state, step, rng)
    plan, omit = (mistake.step, mistake.omit) if mistake else (step, None)
    text = central_answer(plan, omit, view.feedback) if view.agent is None else final_turn(view.agent, plan, omit)
    if view.react:
        text = "Thought: " + text.replace("\nEXECUTE\n", "\nAction:\nEXECUTE\n", 1)
    return Answer(text, family.name, view.agent, mistake.kind if mistake else None, True)


def wrong_chance(errors: ErrorModel, attempt: int, specific: bool) -> float:
    """The chance an answer is wrong, the same for every kind of prompt: by the attempt within the round and
    whether the feedback it answers says which robot failed and why."""
    if attempt > 0 and specific:
        return 1.0 - errors.fix_rate
    return errors.error_rate


def _check(agent: str, assigned: str, step: Step, catch: float, rng: random.Random) -> str:
    """HMAS-2's check of an agent's own action: a right one is agreed to; a wrong or missing one is caught
    with the chance an answer to feedback is right (the family's fix rate), and then named."""
    right = step.actions[agent].text()
    if assigned == right or rng.random() >= catch:
        return "AGREE"
    return f"DISAGREE: {agent} should {right} instead of {assigned or 'doing nothing'}."

