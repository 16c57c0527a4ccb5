"""Runs reproduce (DESIGN): the same tasks and seeds on the same stand-in give byte-identical plans and the same
token counts in two fresh processes, whatever each process planned before and however Python hashes strings;
an extra LLM attempt leaves the generators of the later rounds as they were; a benchmark's scenario does not
depend on which of two concurrent jobs cached its task first."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from sim.plan import Plan, Step
from sim.runner import Cell, StepOutcome
from sim.seeds import LLM, Seeds
from worker.engine.scenarios import scenario
from worker.engine.store import InMemoryStore
from worker.engine.task_model import CachedTask, signature
from worker.llm.client import ChatReply
from worker.llm.loop import plan_with_llm
from worker.llm.planners import CentralPlanner
from worker.standin.config import StandinConfig
from worker.standin.responder import respond

ROOT = Path(__file__).resolve().parents[3]


def _start(families: list[str], hash_seed: int) -> subprocess.Popen:
    env = {**os.environ, "PYTHONHASHSEED": str(hash_seed), "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return subprocess.Popen([sys.executable, "-m", "tests.worker.reproduce", *families], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _results(proc: subprocess.Popen) -> list[dict]:
    out, err = proc.communicate(timeout=900)
    assert proc.returncode == 0, err[-3000:]
    return sorted((json.loads(line) for line in out.splitlines() if line.startswith("{")),
                  key=lambda r: (r["family"], r["task"]))


def test_two_fresh_processes_give_the_same_plans_and_tokens() -> None:
    # The other order: each family's tasks come after different planning in the other process.
    first = _start(["sort_cubes", "pack_grocery"], hash_seed=1)
    second = _start(["pack_grocery", "sort_cubes"], hash_seed=2)
    a, b = _results(first), _results(second)
    assert len(a) == 6 and {r["source"] for r in a} >= {"llm", "s_planner"}
    assert a == b


class _MalformedFirst:
    """The LLM: optionally a reply that does not parse first (so round 1 takes an extra attempt), then the
    stand-in's correct answers."""

    def __init__(self, malformed: bool) -> None:
        self.malformed = malformed

    def chat(self, messages: list[dict[str, str]], max_tokens: int, temperature: float = 0.0) -> ChatReply:
        if self.malformed:
            self.malformed = False
            return ChatReply("no plan here", 100, 4, 0.0)
        answer = respond(messages[0]["content"], StandinConfig(error_rate=0.0, fix_rate=1.0))
        return ChatReply(answer.text, 100, 10, 0.0)


def test_an_extra_attempt_leaves_the_generators_of_later_rounds_as_they_were(cell_of,
                                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    seen: list[Seeds] = []
    run_step = Cell.run_step

    def recording(self: Cell, step: Step, seeds: Seeds, *args: Any, **kwargs: Any) -> StepOutcome:
        seen.append(seeds)
        return run_step(self, step, seeds, *args, **kwargs)

    monkeypatch.setattr(Cell, "run_step", recording)
    runs = []
    for malformed in (False, True):
        seen.clear()
        cell = cell_of("sort_cubes")
        cell.reset(cell.family.sample(5))
        assert plan_with_llm(cell, CentralPlanner(), _MalformedFirst(malformed), 9, max_steps=3).steps
        runs.append(list(seen))
    clean, extra = runs
    assert clean[0] == Seeds(9, LLM, 0, 0) and extra[0] == Seeds(9, LLM, 0, 1)
    assert len(clean) == 3 and extra[1:] == clean[1:] == [Seeds(9, LLM, r, 0) for r in (1, 2)]


def test_a_similar_scenario_does_not_depend_on_the_order_tasks_were_cached_in(cell_of) -> None:
    cell = cell_of("sort_cubes")
    family = cell.family
    specs = [family.sample(s) for s in (1, 2)]
    made = []
    for order in (specs, specs[::-1]):
        store = InMemoryStore()
        for spec in order:
            store.add(CachedTask(family.name, spec, Plan(), 3, signature(family, spec)))
        store.refresh(family.name, family.memo.k)
        made.append(scenario(cell, store, "near", 5).spec.to_dict())
    assert made[0] == made[1]
