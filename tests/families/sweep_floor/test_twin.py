"""Sweep Floor in the twin: tools welded from t = 0 and carried in planning, cubes carried by physics (swept into
the dustpan, riding in it, dumped into the bin), the task checks' RoCoBench messages and the scene text."""

from __future__ import annotations

import math
import random

import mujoco
import numpy as np
import pytest

from sim.families.sweep_floor.layout import CUBES, PAN_ORIGIN_TCP
from sim.geometry import compose
from sim.plan import WAIT, Action, Step
from sim.seeds import EXPERT, Seeds
from sim.state import SceneState
from sim.step_planning import plan_step
from worker.llm.parser import ParseFailure, parse_reply
from worker.llm.prompts import central_prompt
from worker.standin.config import StandinConfig
from worker.standin.mistakes import copied_action
from worker.standin.responder import respond

FAMILY = "sweep_floor"
SEED = 5


@pytest.fixture(scope="module")
def run(cells) -> list[tuple[Step, SceneState]]:
    """The expert on one scene, step by step: each step and the state it leaves."""
    from sim.families import load
    from sim.runner import Cell

    cell = cells.setdefault(FAMILY, Cell(load(FAMILY)))
    cell.reset(cell.family.sample(SEED))
    out = []
    for k in range(cell.family.max_steps):
        step = cell.family.expert_step(cell.twin.state())
        if step is None:
            break
        outcome = cell.run_step(step, Seeds(SEED, EXPERT, k))
        assert outcome.ok, [r.message for r in outcome.reasons]
        out.append((step, cell.twin.state()))
    return out


def test_tools_are_welded_at_reset_held_still_and_carried_in_planning(cell_of) -> None:
    cell = cell_of(FAMILY)
    twin = cell.twin
    cell.reset(cell.family.sample(1))
    assert twin.held == {"Alice": "dustpan", "Bob": "broom"}
    for _ in range(500):
        mujoco.mj_step(twin.model, twin.data)
    tcp = twin.robots["Alice"].tcp_body
    p, _ = compose(twin.data.xpos[tcp], twin.data.xquat[tcp], PAN_ORIGIN_TCP, np.array([1.0, 0, 0, 0]))
    assert np.linalg.norm(twin.data.xpos[twin.objects["dustpan"].body] - p) < 0.001  # the weld's sag
    cell.checker.sync()
    assert {a: h.obj for a, h in cell.checker.held.items()} == {"Alice": "dustpan", "Bob": "broom"}


def test_each_sweep_puts_its_cube_in_the_dustpan_where_it_rides_until_the_dump(run, cell_of) -> None:
    family = cell_of(FAMILY).family
    verbs = [(s.actions["Alice"].verb, s.actions["Bob"].verb) for s, _ in run]
    assert verbs == [("MOVE", "MOVE"), (WAIT, "SWEEP")] * 3 + [("DUMP", WAIT)]
    swept: list[str] = []
    for step, state in run:
        if step.actions["Bob"].verb == "SWEEP":
            swept.append(step.actions["Bob"].obj)
        if step.actions["Alice"].verb != "DUMP":
            assert [c for c in CUBES if family.where(state, c) == "dustpan"] == [c for c in CUBES if c in swept]
    ys = [float(f"{run[0][1].objects[c].position[1]:.2f}") for c in swept]
    assert ys == sorted(ys)  # nearest to Alice first (by y as the scene text gives it)
    final = run[-1][1]
    for c in CUBES:  # each at rest in the bin, on its floor, a wall or another cube
        assert family.where(final, c) == "trash_bin" and final.objects[c].touching & {"trash_bin", *CUBES}, c
    assert family.success(final)


def test_the_task_checks_reject_with_roco_messages_before_anything_moves(run, cell_of) -> None:
    cell = cell_of(FAMILY)
    family = cell.family
    cell.reset(family.sample(SEED))
    cell.run_step(run[0][0], Seeds(SEED, EXPERT, 0))  # both tools at the first cube
    state = cell.twin.state()
    sweep = run[1][0]
    cube = sweep.actions["Bob"].obj
    q = cell.twin.q()
    cases = [
        (Step({"Alice": Action("MOVE", cube), "Bob": Action("SWEEP", cube)}), "Alice must WAIT while Bob SWEEPs"),
        (Step({"Alice": Action("MOVE", "trash_bin"), "Bob": Action(WAIT)}), "MOVE target must be a cube"),
        (Step({"Alice": Action(WAIT), "Bob": Action("DUMP")}), "only the robot holding the dustpan can DUMP"),
        (copied_action(family, state, sweep, random.Random(0)).step, "Alice must WAIT while Bob SWEEPs"),
    ]
    for step, message in cases:
        plan = plan_step(cell.twin, cell.checker, step, np.random.default_rng(0))
        assert not plan.ok and any(message in r.message for r in plan.reasons), (step.lines(), plan.reasons)
    np.testing.assert_array_equal(cell.twin.q(), q)


def test_scene_text_says_which_cube_the_tools_are_in_front_of_and_reads_back(run, cell_of) -> None:
    family = cell_of(FAMILY).family
    step, state = run[0]
    cube = step.actions["Bob"].obj
    text = family.describe(state)
    line = next(x for x in text.splitlines() if x.startswith("Bob's gripper"))
    d = float(line.split(f"in front of {cube} with distance: ")[1].split(",")[0])
    assert d == pytest.approx(math.dist(family.tool_site(state, "Bob")[:2], state.objects[cube].position[:2]),
                              abs=0.006)
    back = family.parse_description(text)
    for c in CUBES:
        assert np.abs(back.objects[c].position - state.objects[c].position).max() <= 0.0051
        assert family.where(back, c) == family.where(state, c)
    assert back.held == {"Alice": "dustpan", "Bob": "broom"}
    assert family.at_cube(back, "Alice", cube) and family.at_cube(back, "Bob", cube)


def test_the_standin_plans_from_the_prompt_and_its_mistakes_are_rejected(run, cell_of) -> None:
    """From the SWEEP round's prompt: a correct reply is the expert's step; every wrong one is a mistake of the
    profile that parsing or the task checks reject."""
    cell = cell_of(FAMILY)
    family = cell.family
    cell.reset(family.sample(SEED))
    cell.run_step(run[0][0], Seeds(SEED, EXPERT, 0))
    state = cell.twin.state()
    prompt = central_prompt(family, state)
    right = parse_reply(family, respond(prompt, StandinConfig(0, 0.0, 1.0)).text)
    assert right.lines() == run[1][0].lines()
    kinds = set()
    for seed in range(12):
        answer = respond(prompt, StandinConfig(seed, 1.0, 0.0))
        kinds.add(answer.mistake)
        parsed = parse_reply(family, answer.text)
        if not isinstance(parsed, ParseFailure):
            assert not plan_step(cell.twin, cell.checker, parsed, np.random.default_rng(0)).ok, answer.text
    assert kinds == set(family.standin.mistakes)
