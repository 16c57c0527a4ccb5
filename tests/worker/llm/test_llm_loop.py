"""The LLM feedback loop in the twin: whole tasks with the stand-in, malformed replies as feedback, the
dialog's turn taking, and continuous planning from executed steps and a failure."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from sim.seeds import Seeds
from worker.llm.client import ChatClient, ChatReply
from worker.llm.loop import plan_with_llm
from worker.llm.planners import PLANNERS, CentralPlanner, RoCoPlanner
from worker.standin.config import StandinConfig
from worker.standin.responder import respond
from worker.standin.server import start_in_thread


class Recording:
    """Passes calls on and keeps every prompt and reply."""

    def __init__(self, inner) -> None:
        self.inner, self.prompts, self.replies = inner, [], []

    def chat(self, messages: list[dict[str, str]], max_tokens: int, temperature: float = 0.0) -> ChatReply:
        assert [m["role"] for m in messages] == ["system"]
        self.prompts.append(messages[0]["content"])
        reply = self.inner.chat(messages, max_tokens, temperature)
        self.replies.append(reply.text)
        return reply


class ScriptedLLM:
    """Stands in for the LLM: the scripted replies first, then the stand-in's correct answers."""

    def __init__(self, *script: str) -> None:
        self.script, self.prompts = list(script), []

    def chat(self, messages: list[dict[str, str]], max_tokens: int, temperature: float = 0.0) -> ChatReply:
        prompt = messages[0]["content"]
        self.prompts.append(prompt)
        text = self.script.pop(0) if self.script else respond(prompt, StandinConfig(error_rate=0.0, fix_rate=1.0)).text
        return ChatReply(text, 100, 10, 0.01)


@pytest.fixture(scope="module")
def exact_llm() -> Iterator[ChatClient]:
    url, stop = start_in_thread(seed=0, error_rate=0.0, fix_rate=1.0)
    with ChatClient(url, "meco-standin") as client:
        yield client
    stop()


@pytest.fixture(scope="module")
def wrong_then_fixed_llm() -> Iterator[ChatClient]:
    url, stop = start_in_thread(seed=0, error_rate=1.0, fix_rate=1.0)
    with ChatClient(url, "meco-standin") as client:
        yield client
    stop()


def _fresh(cell_of, name: str, seed: int):
    cell = cell_of(name)
    cell.reset(cell.family.sample(seed))
    return cell


@pytest.mark.parametrize("name", ["sort_cubes", "pack_grocery"])
def test_central_planning_with_an_exact_llm_solves_the_task(name: str, cell_of, exact_llm) -> None:
    cell = _fresh(cell_of, name, 0)
    result = plan_with_llm(cell, CentralPlanner(), exact_llm, 0)
    assert result.success and cell.family.success(cell.twin.state())
    assert result.usage.calls == result.rounds == len(result.steps) > 0
    assert result.usage.prompt_tokens > 1000 * result.usage.calls / 4 and result.usage.completion_tokens > 0
    assert result.motion_time_s > 0 and result.sim_time_s > 0 and result.last_reasons == []
    assert all(step.trajectory is not None for step in result.steps)


def test_each_mistake_is_fed_back_and_fixed(cell_of, wrong_then_fixed_llm) -> None:
    cell = _fresh(cell_of, "sort_cubes", 4)
    llm = Recording(wrong_then_fixed_llm)
    result = plan_with_llm(cell, CentralPlanner(), llm, 4, max_steps=2)
    assert len(result.steps) == result.rounds == 2 and result.usage.calls == 4
    for first, second in (llm.prompts[0:2], llm.prompts[2:4]):
        assert "Previous Plans Require Improvement:" not in first
        assert "Previous Plans Require Improvement:" in second and second.startswith(first.split("\n\n")[0])
    assert "[Executed Action]" in llm.prompts[2] and "[Executed Action]" not in llm.prompts[1]


def test_malformed_replies_become_feedback_and_a_retry(cell_of) -> None:
    cell = _fresh(cell_of, "sort_cubes", 2)
    llm = ScriptedLLM("\x00 garbage }}", "EXECUTE\nNAME Alice ACTION WAIT\nNAME Bob ACTION WAIT")
    result = plan_with_llm(cell, CentralPlanner(), llm, 2, max_steps=1)
    assert len(result.steps) == 1 and result.usage.calls == 3
    assert "Parsing failed! Response does not contain EXECUTE.\nPrevious response: \x00 garbage }}" in llm.prompts[1]
    assert "Response missing plan for robot Chad." in llm.prompts[2]


def test_a_round_without_a_valid_plan_is_consumed(cell_of) -> None:
    cell = _fresh(cell_of, "sort_cubes", 3)
    all_wait = "EXECUTE\nNAME Alice ACTION WAIT\nNAME Bob ACTION WAIT\nNAME Chad ACTION WAIT"
    llm = ScriptedLLM(*[all_wait] * 3)
    result = plan_with_llm(cell, CentralPlanner(), llm, 3, max_steps=2, max_attempts=3)
    assert result.rounds == 2 and len(result.steps) == 1 and not result.success
    assert "You can't all WAIT" in llm.prompts[1] and "You can't all WAIT" in llm.prompts[2]
    assert "None: no plan passed the checks" in llm.prompts[3]
    assert "Plans below failed to execute" in llm.prompts[3]


def test_continuous_planning_shows_executed_steps_and_the_failure(cell_of, exact_llm) -> None:
    cell = _fresh(cell_of, "sort_cubes", 0)
    first = cell.family.expert_step(cell.twin.state())
    assert cell.run_step(first, Seeds(0)).ok
    failure = "- Goal Step Bob (0.12, 0.60, 0.22):\n   - IK failed: on Bob (0.12, 0.60, 0.22); "
    llm = Recording(exact_llm)
    scene = cell.family.describe(cell.twin.state())
    result = plan_with_llm(cell, CentralPlanner(), llm, 0, executed=[first], failure=failure, max_steps=3)
    prompt = llm.prompts[0]
    assert "[History]\n== Round#1 ==\n[Executed Action]\n" in prompt
    for agent, action in first.actions.items():
        assert f"{agent}: {action.text()}" in prompt
    assert prompt.index("== Current Round ==") < prompt.index(scene) < prompt.index(failure)
    assert "Previous Plans Require Improvement:\n[Environment Feedback]:\n" + failure in prompt
    assert failure not in llm.prompts[1]
    assert result.rounds == 3 and len(result.steps) == 2


def test_roco_dialog_takes_turns_and_replans_at_once(cell_of, wrong_then_fixed_llm) -> None:
    cell = _fresh(cell_of, "sort_cubes", 1)
    llm = Recording(wrong_then_fixed_llm)
    result = plan_with_llm(cell, RoCoPlanner(), llm, 1, max_steps=1)
    assert len(result.steps) == 1
    # Attempt 1: Alice, Bob, Chad (whose plan is wrong); attempt 2: Alice answers the feedback with EXECUTE.
    assert result.usage.calls == 4
    assert [p.splitlines()[-1] for p in llm.prompts] == [f"You are {a}, your response is:"
                                                         for a in ("Alice", "Bob", "Chad", "Alice")]
    assert "[Current Chat]\n[Alice]:\n" in llm.prompts[2] and "[Bob]:\n" in llm.prompts[2]
    assert "[Previous Chat]\n[Alice]:" in llm.prompts[3] and "EXECUTE" in llm.replies[3]


def test_roco_dialog_solves_a_pack_task(cell_of, exact_llm) -> None:
    cell = _fresh(cell_of, "pack_grocery", 2)
    result = plan_with_llm(cell, PLANNERS["roco"](), exact_llm, 2)
    assert result.success and result.usage.calls == 2 * result.rounds


def test_dialog_stops_after_max_calls(cell_of) -> None:
    cell = _fresh(cell_of, "sort_cubes", 1)
    llm = ScriptedLLM(*["Let us think. PROCEED"] * 20)
    result = plan_with_llm(cell, RoCoPlanner(max_calls=4), llm, 1, max_steps=1,
                           max_attempts=1)
    assert result.usage.calls == 4 and result.last_reasons == ["Response does not contain EXECUTE."]
    assert "This is the last call" in llm.prompts[3]
