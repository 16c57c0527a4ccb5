"""Parsing LLM replies in RoCoBench's format: good plans of both families, and every malformed kind as a
ParseFailure with RoCoBench's reason."""

from __future__ import annotations

import pytest

from sim.families import load
from sim.plan import WAIT, Action
from worker.llm.parser import ParseFailure, parse_reply

SORT = load("sort_cubes")
PACK = load("pack_grocery")
P4 = "[(0.10, 0.20, 0.50), (0.00, 0.30, 0.50), (-0.10, 0.35, 0.45), (-0.20, 0.40, 0.35)]"


def test_sort_plan_after_reasoning() -> None:
    reply = ("Alice can reach yellow_trapezoid, so she moves it to the shared panel.\nEXECUTE\n"
             "NAME Alice ACTION PICK yellow_trapezoid PLACE panel3\nNAME Bob ACTION WAIT\n"
             "**NAME Chad ACTION PICK blue_square PLACE panel5**")
    step = parse_reply(SORT, reply)
    assert not isinstance(step, ParseFailure), step
    assert step.actions == {"Alice": Action("PICK", "yellow_trapezoid", "panel3"), "Bob": Action(WAIT),
                            "Chad": Action("PICK", "blue_square", "panel5")}


def test_pack_plan_with_paths() -> None:
    reply = (f"EXECUTE\nNAME Alice ACTION PICK apple PATH {P4}\n"
             f"NAME Bob ACTION PLACE milk bin_back_left PATH {P4}\nEXECUTE\nignored text")
    step = parse_reply(PACK, reply)
    assert not isinstance(step, ParseFailure), step
    alice, bob = step.actions["Alice"], step.actions["Bob"]
    assert (alice.verb, alice.obj, alice.target) == ("PICK", "apple", None)
    assert (bob.verb, bob.obj, bob.target) == ("PLACE", "milk", "bin_back_left")
    assert alice.path == ((0.1, 0.2, 0.5), (0.0, 0.3, 0.5), (-0.1, 0.35, 0.45), (-0.2, 0.4, 0.35))


def test_pack_wait_carries_its_path() -> None:
    step = parse_reply(PACK, f"EXECUTE\nNAME Alice ACTION WAIT PATH {P4}\nNAME Bob ACTION PICK bread PATH {P4}")
    assert step.actions["Alice"].verb == WAIT and len(step.actions["Alice"].path) == 4


@pytest.mark.parametrize(("family", "reply", "reason"), [
    (SORT, "I think the robots should sort the cubes.", "Response does not contain EXECUTE."),
    (SORT, "EXECUTE\n\x00\x01 }{ garbage ]]", "Response does not contain NAME."),
    (SORT, "EXECUTE\nNAME Alice ACTION PICK blue_square PLACE panel3\nNAME Chad ACTION WAIT",
     "Response missing plan for robot Bob."),
    (SORT, "EXECUTE\nNAME Alice ACTION PUSH blue_square\nNAME Bob ACTION WAIT\nNAME Chad ACTION WAIT",
     "Action PUSH blue_square can't be parsed."),
    (SORT, "EXECUTE\nNAME Alice ACTION WAIT\nNAME Alice ACTION WAIT\nNAME Bob ACTION WAIT\nNAME Chad ACTION WAIT",
     "Response must contain exactly one ACTION for each robot"),
    (PACK, "EXECUTE\nNAME Alice ACTION PICK apple\nNAME Bob ACTION WAIT", "Response does not contain PATH."),
    (PACK, f"EXECUTE\nNAME Alice ACTION PICK apple PATH {P4}\nNAME Bob ACTION WAIT",
     "Response missing PATH for robot Bob."),
    (PACK, f"EXECUTE\nNAME Alice ACTION PICK apple PATH [(0.1, 0.2), (0.3, 0.4)]\nNAME Bob ACTION WAIT PATH {P4}",
     "Alice's PATH is missing or badly formatted"),
    (PACK, f"EXECUTE\nNAME Alice ACTION PICK apple PATH [(a, b, c)]\nNAME Bob ACTION WAIT PATH {P4}",
     "Alice's PATH is missing or badly formatted"),
    (PACK, f"EXECUTE\nNAME Alice ACTION PICK apple PATH {P4}\nNAME Bob ACTION WAIT PATH [(0.3, 1.0, 0.6)]",
     "Planned PATH must have exact same number of steps for all agents"),
    (PACK, f"EXECUTE\nNAME Alice ACTION PUT apple table PATH {P4}\nNAME Bob ACTION WAIT PATH {P4}",
     "Action PUT apple table can't be parsed."),
    (PACK, f"EXECUTE\nNAME Alice ACTION PLACE apple PATH {P4}\nNAME Bob ACTION WAIT PATH {P4}",
     "Action PLACE apple can't be parsed."),
])
def test_malformed_replies_fail_with_the_reason(family, reply: str, reason: str) -> None:
    failure = parse_reply(family, reply)
    assert isinstance(failure, ParseFailure)
    assert failure.reason.startswith(reason), failure.reason


@pytest.mark.parametrize("reply", ["", None, 42, "EXECUTE", "EXECUTE NAME ACTION PATH (((", "NAME ACTION " * 50])
def test_garbage_never_raises(reply) -> None:
    assert isinstance(parse_reply(PACK, reply), ParseFailure)
    assert isinstance(parse_reply(SORT, reply), ParseFailure)
