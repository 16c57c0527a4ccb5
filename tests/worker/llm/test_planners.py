"""HMAS-2 and ReAct behind the planner interface, against the real stand-in over HTTP: they plan a task end to
end, and HMAS-2's agents catch an injected mistake in their own assignment so the central planner re-plans."""

from __future__ import annotations

import pytest

from worker.llm.client import ChatClient
from worker.llm.loop import plan_with_llm
from worker.llm.planner import RoundView
from worker.llm.planners import PLANNERS
from worker.standin.server import start_in_thread


@pytest.mark.parametrize("name", ["hmas2", "react"])
def test_the_planner_solves_a_task_with_a_stand_in_that_never_errs(name: str, standin: str, cell_of) -> None:
    cell = cell_of("sort_cubes")
    cell.reset(cell.family.sample(3))
    with ChatClient(standin, "meco-standin") as client:
        out = plan_with_llm(cell, PLANNERS[name](), client, 3, max_steps=cell.family.max_steps)
    assert out.success and out.usage.calls >= len(out.steps)
    if name == "hmas2":  # one central call and one check per robot each round, no re-plan
        assert out.usage.calls == len(out.steps) * (1 + len(cell.family.agents))


def test_hmas2_agents_catch_a_wrong_assignment_and_the_central_planner_replans(cell_of) -> None:
    """error_rate 1: every first central answer has a mistake; fix_rate 1: the agents catch every one and the
    re-plan with their feedback is right."""
    url, stop = start_in_thread(seed=0, quiet=True, error_rate=1.0, fix_rate=1.0)
    cell = cell_of("sort_cubes")
    cell.reset(cell.family.sample(3))
    planner = PLANNERS["hmas2"]()
    try:
        with ChatClient(url, "meco-standin") as client:
            attempt = planner.attempt(client, RoundView(cell.family, cell.twin.state()))
    finally:
        stop()
    checks = [t for t in attempt.transcript if t.startswith("[")]
    assert any("DISAGREE" in t for t in checks), attempt.transcript
    assert len(attempt.calls) == 2 + len(cell.family.agents)  # proposal, checks, re-plan
    assert "[Agent Feedback]:" in attempt.prompts[-1]
    expert = cell.family.expert_step(cell.twin.state())
    assert all(line in attempt.reply for line in expert.lines())
