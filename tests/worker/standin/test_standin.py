"""The offline LLM stand-in: the OpenAI response shape, mistakes that validation rejects and that feedback
fixes, determinism under its seed, and dialog turns."""

from __future__ import annotations

from dataclasses import replace

import httpx
import numpy as np
import pytest

from sim.families.profile import ErrorModel
from sim.plan import Step
from sim.step_planning import plan_step
from worker.engine.engine import sampling_seed
from worker.llm.client import ChatClient
from worker.llm.parser import ParseFailure, parse_reply
from worker.llm.prompts import central_prompt, dialog_prompt, failure_feedback, validation_feedback
from worker.standin.config import StandinConfig
from worker.standin.reading import read_prompt
from worker.standin.responder import respond, wrong_chance
from worker.standin.server import start_in_thread

ALWAYS_WRONG_THEN_FIXED = StandinConfig(seed=0, error_rate=1.0, fix_rate=1.0)


def same_actions(got: Step, expected: Step) -> bool:
    """The same actions; PATHs agree to 2 cm (the stand-in plans from the scene text's rounded numbers)."""
    if got.actions.keys() != expected.actions.keys():
        return False
    for agent, e in expected.actions.items():
        g = got.actions[agent]
        if (g.verb, g.obj, g.target) != (e.verb, e.obj, e.target) or (g.path is None) != (e.path is None):
            return False
        if e.path is not None and (len(g.path) != len(e.path) or np.abs(np.subtract(g.path, e.path)).max() > 0.02):
            return False
    return True


def _cell(cell_of, name: str, seed: int):
    cell = cell_of(name)
    cell.reset(cell.family.sample(seed))
    return cell


def test_chat_completions_response_shape() -> None:
    url, stop = start_in_thread(seed=3)
    try:
        models = httpx.get(f"{url}/models").json()
        prompt = "[Task Description] nothing we know"
        bad = httpx.post(f"{url}/chat/completions", json={"messages": [{"role": "system", "content": prompt}]})
        missing = httpx.post(f"{url}/chat/completions", json={"model": "m"})
    finally:
        stop()
    assert models["object"] == "list" and models["data"][0]["id"]
    assert bad.status_code == 400 and "family" in bad.json()["error"]["message"]
    assert missing.status_code == 400 and "messages" in missing.json()["error"]["message"]


def test_reply_counts_tokens_and_has_openai_fields(cell_of) -> None:
    cell = _cell(cell_of, "pack_grocery", 1)
    url, stop = start_in_thread(seed=0, error_rate=0.0)
    try:
        prompt = central_prompt(cell.family, cell.twin.state())
        body = httpx.post(f"{url}/chat/completions", json={"model": "deepseek-chat", "max_tokens": 1024,
                                                            "messages": [{"role": "system", "content": prompt}]}).json()
    finally:
        stop()
    assert {"id", "object", "created", "model", "choices", "usage"} <= set(body)
    assert body["object"] == "chat.completion" and body["model"] == "deepseek-chat"
    choice = body["choices"][0]
    assert choice["finish_reason"] == "stop" and choice["message"]["role"] == "assistant"
    usage = body["usage"]
    assert 800 < usage["prompt_tokens"] < len(prompt) / 2
    assert usage["total_tokens"] == usage["prompt_tokens"] + usage["completion_tokens"] > usage["prompt_tokens"]
    text = choice["message"]["content"]
    assert text.index("EXECUTE") > 20  # some reasoning first
    assert parse_reply(cell.family, text).actions.keys() == {"Alice", "Bob"}


@pytest.mark.parametrize(("name", "seed"), [("sort_cubes", 0), ("sort_cubes", 1), ("pack_grocery", 0),
                                            ("pack_grocery", 3)])
def test_wrong_plan_first_then_the_correct_one_from_feedback(name: str, seed: int, cell_of) -> None:
    cell = _cell(cell_of, name, seed)
    family, state = cell.family, cell.twin.state()
    first = respond(central_prompt(family, state), ALWAYS_WRONG_THEN_FIXED)
    assert first.mistake is not None
    parsed = parse_reply(family, first.text)
    if isinstance(parsed, ParseFailure):
        feedback = f"Parsing failed! {parsed.reason}"
        assert first.mistake == "missing_line"
    else:
        result = plan_step(cell.twin, cell.checker, parsed, np.random.default_rng(0))
        assert not result.ok
        feedback = validation_feedback(parsed, result.reasons)
    second = respond(central_prompt(family, state, feedback=[feedback]), ALWAYS_WRONG_THEN_FIXED)
    assert second.mistake is None
    assert same_actions(parse_reply(family, second.text), family.expert_step(state))


def test_every_kind_of_mistake_is_made(cell_of) -> None:
    kinds = {"sort_cubes": set(), "pack_grocery": set()}
    for name in kinds:
        cell = _cell(cell_of, name, 0)
        for seed in range(40):
            answer = respond(central_prompt(cell.family, cell.twin.state()), StandinConfig(seed, 1.0, 0.0))
            kinds[name].add(answer.mistake)
    assert kinds["sort_cubes"] == {"wrong_target", "unreachable_pick", "missing_line"}
    assert kinds["pack_grocery"] == {"wall_collision", "robot_collision", "too_high", "missing_line"}


def test_same_seed_and_prompt_give_the_same_reply_across_servers(cell_of) -> None:
    cell = _cell(cell_of, "sort_cubes", 4)
    prompts = [central_prompt(cell.family, cell.twin.state(), feedback=[f"[Environment Feedback]:\nround {i}"])
               for i in range(6)]
    replies = []
    for order in (prompts, prompts[::-1]):
        url, stop = start_in_thread(seed=11, error_rate=0.5, fix_rate=0.5)
        try:
            got = {p: httpx.post(f"{url}/chat/completions", json={"messages": [{"role": "system", "content": p}]})
                   .json()["choices"][0]["message"]["content"] for p in order}
        finally:
            stop()
        replies.append(got)
    assert replies[0] == replies[1]
    assert len(set(replies[0].values())) > 1  # the prompt, not the call count, drives the choices


def test_dialog_turns_propose_then_the_last_speaker_executes(cell_of) -> None:
    cell = _cell(cell_of, "sort_cubes", 0)
    family, state = cell.family, cell.twin.state()
    config = StandinConfig(seed=0, error_rate=0.0)
    alice = respond(dialog_prompt(family, state, "Alice"), config)
    assert alice.speaker == "Alice" and not alice.plan and "EXECUTE" not in alice.text and "PROCEED" in alice.text
    chad = respond(dialog_prompt(family, state, "Chad", current_chat=["[Alice]:\n" + alice.text]), config)
    assert chad.plan and same_actions(parse_reply(family, chad.text), family.expert_step(state))
    replan = respond(dialog_prompt(family, state, "Alice", previous_chat=["[Chad]:\n" + chad.text],
                                   feedback=[failure_feedback("- Goal Step:\n   - IK failed")]), config)
    assert replan.plan and replan.speaker == "Alice"
    last = respond(dialog_prompt(family, state, "Bob", last_call=True), config)
    assert last.plan and last.speaker == "Bob"


def test_fresh_continuation_and_feedback_prompts_share_one_error_model(cell_of) -> None:
    """Who built the prompt does not matter: a continuation's opening feedback (why the S-Planner's step
    failed) is attempt 0, like a fresh prompt; a later attempt is fixed at fix_rate only if its feedback names
    a robot and a reason; "not complete" is answered like a fresh prompt."""
    cell = _cell(cell_of, "sort_cubes", 0)
    family, state = cell.family, cell.twin.state()
    expert = family.expert_step(state)
    agent = next(iter(expert.actions))
    reason = f"{agent}'s ACTION is not valid, the cube can only be placed on its own panel"
    prompts = {"fresh": central_prompt(family, state),
               "continuation": central_prompt(family, state, feedback=[failure_feedback(reason)]),
               "vague": central_prompt(family, state, feedback=[
                   validation_feedback(expert, []) + "\nThe task is not complete."]),
               "specific": central_prompt(family, state, feedback=[validation_feedback(expert, []) + "\n" + reason])}
    views = {k: read_prompt(p) for k, p in prompts.items()}
    assert (views["fresh"].attempt, views["continuation"].attempt) == (0, 0)
    assert views["specific"].attempt == views["vague"].attempt == 1
    assert views["specific"].specific and not views["vague"].specific
    errors = ErrorModel(0.4, 0.9)
    chances = {k: wrong_chance(errors, v.attempt, v.specific) for k, v in views.items()}
    assert chances == {"fresh": 0.4, "continuation": 0.4, "vague": 0.4, "specific": pytest.approx(0.1)}
    config = StandinConfig(0, 0.4, 0.9)  # measured: the same share of mistakes, fresh or continued
    rates = {k: sum(respond(prompts[k] + f"\n(seed {s})", config).mistake is not None for s in range(300)) / 300
             for k in ("fresh", "continuation")}
    assert abs(rates["fresh"] - 0.4) < 0.08 and abs(rates["continuation"] - 0.4) < 0.08, rates


def test_a_poor_plan_is_a_detour_its_robots_can_carry_out(cell_of) -> None:
    """Sort's poor plan takes a cube to a hand-over panel its robot reaches and no other cube or action uses, in
    answer to a fresh prompt or to feedback alike; the twin plans the step, so it costs a step, not a failure.
    Where no such panel exists (Alice's only move is to hand over on panel3), the answer stays the expert's."""
    config = StandinConfig(seed=0, error_rate=0.0, fix_rate=1.0, poor_rate=1.0)
    detours = 0
    for seed in range(6):
        cell = _cell(cell_of, "sort_cubes", seed)
        family, state = cell.family, cell.twin.state()
        expert = family.expert_step(state)
        reason = f"{next(iter(expert.actions))}'s ACTION is not valid, the cube can only be placed on its own panel"
        for feedback in ([], [validation_feedback(expert, []) + "\n" + reason]):
            answer = respond(central_prompt(family, state, feedback=feedback), config)
            step = parse_reply(family, answer.text)
            if answer.mistake is None:
                assert same_actions(step, expert)
                continue
            assert answer.mistake == "detour"
            detours += 1
            moved = [(a, act) for a, act in step.actions.items() if act.target != expert.actions[a].target]
            assert len(moved) == 1
            act = moved[0][1]
            assert act.target in ("panel3", "panel5")
            assert not family.rule_violations(state, step)
            others = {family.region_of(o, s.position) for o, s in state.objects.items() if o != act.obj}
            assert act.target not in others
            planned = plan_step(cell.twin, cell.checker, step, np.random.default_rng(0))
            assert planned.ok, planned.reasons
    assert detours >= 4


def test_two_tasks_whose_prompts_read_alike_are_two_draws_and_one_task_asked_again_is_one(cell_of) -> None:
    """Sort's scene text is symbolic: two near scenes read the same. The client sends each task's sampling seed
    (its planning seed and exact scene), so the stand-in's choices are the task's, not the prompt text's."""
    cell = _cell(cell_of, "sort_cubes", 4)
    spec = cell.family.sample(4)
    moved = replace(spec, objects={**spec.objects, "blue_square": replace(
        spec.objects["blue_square"], position=tuple(np.add(spec.objects["blue_square"].position, (0.001, 0, 0))))})
    prompt = central_prompt(cell.family, cell.twin.state())
    assert sampling_seed(0, spec) == sampling_seed(0, spec) != sampling_seed(0, moved) != sampling_seed(1, moved)
    cell.reset(moved)
    assert central_prompt(cell.family, cell.twin.state()) == prompt  # a near copy reads the same
    config = StandinConfig(seed=0, error_rate=0.5, fix_rate=0.5)
    copies = [replace(spec, objects={**spec.objects, "blue_square": replace(spec.objects["blue_square"], position=(
        spec.objects["blue_square"].position[0] + 1e-5 * i, *spec.objects["blue_square"].position[1:]))})
        for i in range(400)]  # S2's case for plain planning: 400 similar tasks, one prompt text
    wrong = [respond(prompt, config, sampling_seed(0, c)).mistake is not None for c in copies]
    assert 0.4 < sum(wrong) / len(wrong) < 0.6  # at the error rate, as S1's fresh scenes: 4 standard deviations
    assert len({respond(prompt, config).mistake is None for _ in copies[:5]}) == 1  # without the seed: one draw
    assert [respond(prompt, config, s).text for s in range(10)] == [respond(prompt, config, s).text for s in range(10)]
    url, stop = start_in_thread(seed=0, error_rate=0.5, fix_rate=0.5)
    try:
        with ChatClient(url, "meco-standin") as client:
            over_http = [client.chat([{"role": "system", "content": prompt}], 2000, seed=s).text for s in range(10)]
            refused = httpx.post(f"{url}/chat/completions", json={"messages": [{"role": "system", "content": prompt}],
                                                                  "seed": "one"})
    finally:
        stop()
    assert over_http == [respond(prompt, config, s).text for s in range(10)] and len(set(over_http)) > 1
    assert refused.status_code == 400 and "'seed' must be an integer" in refused.text


def test_a_silent_mistake_passes_validation_and_leaves_the_task_worse_off(cell_of) -> None:
    """A silent mistake is a wrong answer the twin lets through: Sort's cube put down on a plain panel that is
    not where the expert takes it, a step its robot plans and carries out; without a silent rate, every wrong
    answer is one validation rejects."""
    silent = StandinConfig(seed=0, error_rate=1.0, fix_rate=0.0, silent_rate=1.0)
    made = 0
    for seed in range(4):
        cell = _cell(cell_of, "sort_cubes", seed)
        family, state = cell.family, cell.twin.state()
        expert = family.expert_step(state)
        answer = respond(central_prompt(family, state), silent)
        assert respond(central_prompt(family, state), replace(silent, silent_rate=None)).mistake != "misplaced"
        if answer.mistake != "misplaced":
            continue
        made += 1
        step = parse_reply(family, answer.text)
        moved = [act for a, act in step.actions.items() if act.target != expert.actions[a].target]
        assert len(moved) == 1 and moved[0].target in family.standin.misplacements[moved[0].obj]
        assert not family.rule_violations(state, step)
        planned = plan_step(cell.twin, cell.checker, step, np.random.default_rng(0))
        assert planned.ok, planned.reasons
    assert made >= 2
