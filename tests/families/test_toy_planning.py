"""The toy family through the generic layers: its grammar in the parser, its prompts and profile in the stand-in,
the LLM feedback loop (a mistake fixed from feedback included), similarity search with Pi, alpha over its own
verbs, and the S-Planner solving a similar task without an LLM call."""

from __future__ import annotations

from collections.abc import Iterator

import httpx
import pytest

from sim.plan import WAIT, Action, Step
from sim.runner import Cell
from sim.task import ObjectPose, TaskSpec
from worker.engine.engine import Engine
from worker.engine.ranking import search
from worker.engine.similarity import reuse_ratio
from worker.engine.store import InMemoryStore
from worker.engine.task_model import CachedTask, signature
from worker.llm.client import ChatClient
from worker.llm.loop import plan_with_llm
from worker.llm.parser import ParseFailure, parse_reply
from worker.llm.planners import CentralPlanner
from worker.llm.prompts import central_prompt, dialog_prompt
from worker.standin.config import StandinConfig
from worker.standin.responder import respond
from worker.standin.server import start_in_thread

pytestmark = pytest.mark.usefixtures("toy_registered")
STACK = Step({"Alice": Action("STACK", "block_a", "block_b"), "Bob": Action(WAIT)})


def _standin(error_rate: float) -> Iterator[ChatClient]:
    """A stand-in that errs at `error_rate` on a fresh round and fixes every mistake it is told of."""
    url, stop = start_in_thread(seed=0, error_rate=error_rate, fix_rate=1.0, quiet=True)
    with ChatClient(url, "meco-standin") as client:
        yield client
    stop()


@pytest.fixture(scope="module")
def exact_llm() -> Iterator[ChatClient]:
    yield from _standin(0.0)


@pytest.fixture(scope="module")
def wrong_then_fixed_llm() -> Iterator[ChatClient]:
    yield from _standin(1.0)


def _moved(spec: TaskSpec, dx: float) -> TaskSpec:
    """Every block `dx` [m] further along x: the same regions if dx is small."""
    return TaskSpec(spec.family, {n: ObjectPose((p.position[0] + dx, *p.position[1:]), p.yaw)
                                  for n, p in spec.objects.items()})


def test_the_parser_reads_the_toy_grammar(toy: Cell) -> None:
    family = toy.family
    step = parse_reply(family, "Alice stacks.\nEXECUTE\nNAME Alice ACTION STACK block_a block_b\nNAME Bob ACTION WAIT")
    assert step == STACK
    cap = parse_reply(family, "EXECUTE\nNAME Alice ACTION WAIT\nNAME Bob ACTION PLACE cap block_a")
    assert cap.actions["Bob"] == Action("PLACE", "cap", "block_a")
    for text, reason in (("STACK block_a", "Action STACK block_a can't be parsed."),
                         ("PICK block_a PLACE block_b", "Action PICK block_a PLACE block_b can't be parsed.")):
        failure = parse_reply(family, f"EXECUTE\nNAME Alice ACTION {text}\nNAME Bob ACTION WAIT")
        assert isinstance(failure, ParseFailure) and failure.reason == reason


def test_the_prompts_carry_the_toy_texts_and_its_agent_note(toy: Cell) -> None:
    family, state = toy.family, toy.twin.state()
    prompt = central_prompt(family, state)
    assert prompt.startswith(family.texts.task_context) and "STACK <block> <block>" in prompt
    assert "[How to plan PATH]" not in prompt and "PATH" not in prompt
    assert family.texts.agent_note in dialog_prompt(family, state, "Bob")
    assert "you can't all WAIT" not in dialog_prompt(family, state, "Bob")


def test_the_standin_answers_the_toy_central_prompt(toy: Cell) -> None:
    url, stop = start_in_thread(seed=0, error_rate=0.0, fix_rate=1.0, quiet=True)
    try:
        prompt = central_prompt(toy.family, toy.twin.state())
        body = httpx.post(f"{url}/chat/completions", json={"messages": [{"role": "system", "content": prompt}]},
                          timeout=30).json()
    finally:
        stop()
    text = body["choices"][0]["message"]["content"]
    assert parse_reply(toy.family, text) == STACK
    assert body["usage"]["prompt_tokens"] > 100


def test_the_toy_profile_makes_its_mistakes_and_they_are_fixed_from_feedback(toy: Cell) -> None:
    family, state = toy.family, toy.twin.state()
    kinds = {respond(central_prompt(family, state), StandinConfig(seed, 1.0, 0.0)).mistake for seed in range(30)}
    assert kinds == {"wrong_target", "missing_line"}
    wrong = parse_reply(family, respond(central_prompt(family, state), StandinConfig(1, 1.0, 1.0)).text)
    assert isinstance(wrong, ParseFailure) or wrong.actions["Alice"] == Action("STACK", "block_a", "cap")
    feedback = "[Environment Feedback]:\n- Previous Plan:\nNAME Alice ACTION STACK block_a cap\nAlice's ACTION is wrong"
    fixed = respond(central_prompt(family, state, feedback=[feedback]), StandinConfig(1, 1.0, 1.0))
    assert fixed.mistake is None and parse_reply(family, fixed.text) == STACK


def test_the_llm_loop_solves_a_toy_task(toy: Cell, exact_llm: ChatClient) -> None:
    toy.reset(toy.family.sample(1))
    result = plan_with_llm(toy, CentralPlanner(), exact_llm, 1)
    assert result.success and toy.family.success(toy.twin.state())
    assert [s.lines() for s in result.steps] == [
        ["NAME Alice ACTION STACK block_a block_b", "NAME Bob ACTION WAIT"],
        ["NAME Alice ACTION WAIT", "NAME Bob ACTION PLACE cap block_a"]]
    assert result.usage.calls == 2 and result.rounds == 2


def test_an_injected_mistake_is_fixed_through_the_loop(toy: Cell, wrong_then_fixed_llm: ChatClient) -> None:
    toy.reset(toy.family.sample(2))
    result = plan_with_llm(toy, CentralPlanner(), wrong_then_fixed_llm, 2)
    assert result.success and len(result.steps) == 2
    assert result.usage.calls == 4  # each round: a wrong plan, rejected, then the one fixed from the feedback


@pytest.fixture
def toy_reference(toy: Cell) -> CachedTask:
    spec = toy.family.sample(3)
    outcome = toy.run_expert(spec, 3)
    assert outcome.success, outcome.reason
    return CachedTask("toy", spec, outcome.plan, len(outcome.plan.steps), signature(toy.family, spec))


def test_alpha_measures_the_toy_verbs_and_the_cap_held_from_reset(toy: Cell, toy_reference: CachedTask) -> None:
    toy.reset(toy_reference.spec)
    sim = reuse_ratio(toy, toy_reference, toy_reference.spec)
    # Alice's STACK and Bob's PLACE of the cap he holds from reset: both measured, though STACK is no PICK.
    assert len(sim.alphas) == 2, sim
    assert sim.alphas[0] == pytest.approx(1.0) and 0.5 < sim.alphas[1] <= 1.0, sim


def test_search_finds_a_cached_toy_task_by_its_regions(toy: Cell, toy_reference: CachedTask) -> None:
    near = _moved(toy_reference.spec, 0.01)
    toy.reset(near)
    match = search(toy, [toy_reference], near)
    assert match is not None and match.task is toy_reference
    assert match.similarity.reason == "every object stays in its region"
    swapped = TaskSpec("toy", {"block_a": toy_reference.spec.objects["block_b"],
                               "block_b": toy_reference.spec.objects["block_a"]})
    toy.reset(swapped)
    assert search(toy, [toy_reference], swapped) is None


def test_the_splanner_solves_a_similar_toy_task_without_an_llm(cells, toy: Cell, exact_llm: ChatClient) -> None:
    engine = Engine(exact_llm, "central")
    engine.cells = cells
    store = InMemoryStore()
    spec = toy.family.sample(4)
    first = engine.solve(store, spec, seed=4)
    assert first.success and first.source == "llm" and first.metrics.llm_calls == 2
    assert first.admission.admitted and len(store.cache_table("toy")) == 1
    second = engine.solve(store, _moved(spec, 0.01), seed=5)
    assert second.success, second.error or second.splanner_failure
    assert second.source == "s_planner" and second.reference_task == store.cache_table("toy")[0].id
    assert second.metrics.llm_calls == 0 and second.metrics.prompt_tokens == 0
