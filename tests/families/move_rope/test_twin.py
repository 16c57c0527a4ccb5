"""Tests for sim/families/move_rope/: the cable, the grammar and rules, the wall's hand clearance, the expert."""

from __future__ import annotations

import numpy as np

from sim.families import load
from sim.families.move_rope.layout import ENDS, LINKS, SPACING, WALL_CLEARANCE
from sim.plan import WAIT, Action, Step
from sim.seeds import EXPERT, Seeds
from sim.task import ObjectPose, TaskSpec
from worker.llm.parser import ParseFailure, parse_reply

ROPE = load("move_rope")


def test_reset_curves_the_rope_on_the_table_within_its_length(cell_of) -> None:
    cell = cell_of("move_rope")
    for seed in (0, 5):
        cell.reset(ROPE.sample(seed))
        state = cell.twin.state()
        a, b = (state.objects[e].position for e in ENDS)
        assert 0.5 < np.linalg.norm(a[:2] - b[:2]) <= (LINKS - 1) * SPACING + 1e-3
        assert abs(a[2] - 0.16) < 0.005 and abs(b[2] - 0.16) < 0.005  # lying on the table top (0.15 + radius)
        assert "table" in state.objects["rope"].touching
        assert set(state.obstacles) == {"obstacle_wall"}


def test_a_reply_reads_as_pick_and_put_with_paths() -> None:
    path = "[(0.0, 0.1, 0.5), (-0.2, 0.2, 0.5), (-0.4, 0.3, 0.5), (-0.6, 0.4, 0.4), (-0.8, 0.5, 0.2)]"
    reply = (f"EXECUTE\nNAME Alice ACTION PICK rope_front_end PATH {path}\n"
             f"NAME Bob ACTION PUT rope_back_end groove_right_end PATH {path}")
    step = parse_reply(ROPE, reply)
    assert not isinstance(step, ParseFailure), step
    assert step.actions["Alice"].verb == "PICK" and step.actions["Alice"].obj == "rope_front_end"
    bob = step.actions["Bob"]
    assert (bob.verb, bob.obj, bob.target, len(bob.path)) == ("PUT", "rope_back_end", "groove_right_end", 5)
    assert isinstance(parse_reply(ROPE, "EXECUTE\nNAME Alice ACTION PICK rope_front_end"), ParseFailure)


def test_both_robots_must_act_together(cell_of) -> None:
    cell = cell_of("move_rope")
    cell.reset(ROPE.sample(0))
    state = cell.twin.state()
    expert = ROPE.expert_step(state)
    assert ROPE.rule_violations(state, expert) == []
    alone = Step({"Alice": expert.actions["Alice"], "Bob": ROPE.idle_action(state, "Bob")})
    assert any("Bob's ACTION is not supported" in m for m in ROPE.rule_violations(state, alone))
    early = Step({"Alice": expert.actions["Alice"],
                  "Bob": Action("PUT", expert.actions["Bob"].obj, "groove_right_end", expert.actions["Bob"].path)})
    messages = ROPE.rule_violations(state, early)
    assert any("not in contact" in m for m in messages) and any("together" in m for m in messages)
    same = Step({"Alice": expert.actions["Alice"], "Bob": Action("PICK", expert.actions["Alice"].obj,
                                                                 path=expert.actions["Bob"].path)})
    assert any("can't both PICK" in m for m in ROPE.rule_violations(state, same))
    assert Action(WAIT).verb not in ROPE.grammar.path_verbs or ROPE.grammar.takes_path(WAIT)


def test_hands_keep_a_tenth_of_a_metre_from_the_wall(cell_of) -> None:
    """The wall's clearance counts for the grippers, in planning and in a dense check (threshold 0) alike."""
    cell = cell_of("move_rope")
    cell.reset(ROPE.sample(0))
    twin, checker = cell.twin, cell.checker
    mocap = twin.obstacles["obstacle_wall"].mocap
    saved = twin.data.mocap_pos[mocap].copy()
    ee = twin.state().ee["Alice"][0]
    verdicts = {}
    try:
        for gap in (0.05, 0.2):  # [m] from Alice's gripper at home down to the wall's top face
            twin.data.mocap_pos[mocap] = [ee[0], ee[1], ee[2] - 0.08 - gap]
            checker.sync()
            verdicts[gap] = ("Alice", "obstacle_wall") in checker.collisions(twin.q(), checker.allowed(), 0.0)
    finally:
        twin.data.mocap_pos[mocap] = saved
        checker.sync()
    assert verdicts == {0.05: True, 0.2: False}
    assert WALL_CLEARANCE == 0.1


def test_expert_carries_the_rope_held_by_both_into_the_groove(cell_of) -> None:
    cell = cell_of("move_rope")
    cell.reset(ROPE.sample(2))
    pick = ROPE.expert_step(cell.twin.state())
    assert cell.run_step(pick, Seeds(2, EXPERT, 0)).ok
    state = cell.twin.state()
    assert set(state.held.values()) == set(ENDS)  # one rope held by two robots at once
    put = ROPE.expert_step(state)
    assert {a.verb for a in put.actions.values()} == {"PUT"}
    assert cell.run_step(put, Seeds(2, EXPERT, 1)).ok
    final = cell.twin.state()
    assert ROPE.success(final)
    a, b = (final.objects[e].position for e in ENDS)
    assert np.linalg.norm(a - b) <= (LINKS - 1) * SPACING + 0.005  # never stretched past its length


def test_scene_text_reads_back(cell_of) -> None:
    """What the stand-in plans from: ends, wall (from its two top corners) and grippers, to the text's 0.01 m."""
    cell = cell_of("move_rope")
    cell.reset(ROPE.sample(4))
    state = cell.twin.state()
    text = ROPE.describe(state)
    assert "obstacle_wall_front_top" in text and "obstacle_wall_back_top" in text
    back = ROPE.parse_description(text)
    for e in ENDS:
        assert np.abs(back.objects[e].position - state.objects[e].position).max() <= 0.006
    wall, read = state.obstacles["obstacle_wall"], back.obstacles["obstacle_wall"]
    assert np.abs(read.position - wall.position).max() <= 0.01
    assert abs(abs(float(np.dot(read.quat, wall.quat))) - 1.0) < 1e-3
    assert ROPE.expert_step(back).actions.keys() == {"Alice", "Bob"}


def test_a_scene_with_an_end_off_the_table_is_refused(cell_of) -> None:
    cell = cell_of("move_rope")
    spec = ROPE.sample(0)
    off = TaskSpec(spec.family, {"rope": ObjectPose((-1.25, 0.6, 0.2), 0.52)}, spec.obstacles, seed=1)  # unfixed seed 1
    refusal = cell.reset(off).refusal
    assert refusal is not None and "hangs off the table" in refusal
    assert cell.reset(spec).refusal is None
