"""Prompts of the Central and RoCo dialog planners: headings in RoCoBench's order, the scene, the history,
the feedback messages, and sizes in the range RoCoBench's prompts have (facts 11.4)."""

from __future__ import annotations

from sim.plan import WAIT, Action, Step
from sim.reasons import Reason
from worker.llm.prompts import (
    FAILED_EXECUTION,
    RoundRecord,
    central_parse_feedback,
    central_prompt,
    dialog_parse_feedback,
    dialog_prompt,
    executed_lines,
    failure_feedback,
    validation_feedback,
)


def _state(cell_of, name: str, seed: int = 0):
    cell = cell_of(name)
    cell.reset(cell.family.sample(seed))
    return cell.family, cell.twin.state()


SORT_STEP = Step({"Alice": Action("PICK", "yellow_trapezoid", "panel3"), "Bob": Action(WAIT), "Chad": Action(WAIT)})


def test_central_prompt_order_scene_history_and_feedback(cell_of) -> None:
    family, state = _state(cell_of, "sort_cubes")
    history = [RoundRecord(("my earlier reasoning\nEXECUTE\n...",), executed_lines(SORT_STEP))]
    reasons = [Reason("reach", "Reachability failed: Out of reach: Chad (-0.40, 0.50, 0.20); ", "Chad")]
    feedback = [validation_feedback(SORT_STEP, reasons), central_parse_feedback("Response missing plan for robot Bob.",
                                                                                 "EXECUTE\nNAME Alice ACTION WAIT")]
    prompt = central_prompt(family, state, history, feedback, failed_plan=SORT_STEP.lines())
    order = [family.texts.task_context, "[Action Options]", "[Action Output Instruction]", "[History]",
             "== Round#1 ==", "[Response History]", "my earlier reasoning", "[Executed Action]",
             "Alice: PICK yellow_trapezoid PLACE panel3", "== Current Round ==", family.describe(state),
             FAILED_EXECUTION, "Previous Plans Require Improvement:", "[Environment Feedback]:\n- Previous Plan:\n"
             "NAME Alice ACTION PICK yellow_trapezoid PLACE panel3\nNAME Bob ACTION WAIT\nNAME Chad ACTION WAIT\n"
             "- Goal Step:\n   - Reachability failed: Out of reach: Chad (-0.40, 0.50, 0.20); ",
             "Parsing failed! Response missing plan for robot Bob.\nPrevious response: EXECUTE\nNAME Alice ACTION WAIT"
             "\nRe-format to strictly follow [Action Output Instruction]!", "Your reasoning and final plan output are:"]
    positions = [prompt.find(part) for part in order]
    assert -1 not in positions, [p for p, i in zip(order, positions, strict=True) if i < 0]
    assert positions == sorted(positions)


def test_first_round_prompt_has_no_history_or_feedback(cell_of) -> None:
    family, state = _state(cell_of, "pack_grocery")
    prompt = central_prompt(family, state)
    assert "[History]" not in prompt and "Previous Plans Require Improvement" not in prompt
    assert "[How to plan PATH]" in prompt and family.describe(state) in prompt


def test_prompt_sizes_are_in_rocobench_range(cell_of) -> None:
    sort, s_state = _state(cell_of, "sort_cubes")
    pack, p_state = _state(cell_of, "pack_grocery")
    assert 1600 <= len(central_prompt(sort, s_state)) <= 2200  # RoCoBench 1,822
    assert 3400 <= len(central_prompt(pack, p_state)) <= 4400  # RoCoBench 3,894
    for agent in ("Alice", "Bob", "Chad"):
        assert 1800 <= len(dialog_prompt(sort, s_state, agent)) <= 2600  # RoCoBench 2,100
    assert 3700 <= len(dialog_prompt(pack, p_state, "Bob")) <= 4600  # RoCoBench 4,165


def test_dialog_prompt_sections_and_user_line(cell_of) -> None:
    family, state = _state(cell_of, "sort_cubes")
    parse_fb = dialog_parse_feedback("Chad", "EXECUTE\nNAME Chad ACTION WAIT", "Response missing plan for robot Alice.")
    prompt = dialog_prompt(family, state, "Bob", history=[RoundRecord(("[Alice]:\nI move.",), ("Alice: WAIT",))],
                           previous_chat=["[Chad]:\nEXECUTE\nNAME Chad ACTION WAIT"], feedback=[parse_fb],
                           current_chat=["[Alice]:\nI will WAIT. PROCEED"])
    order = ["[Action Options]", "[History]", "[Chat History]", "[Alice]:\nI move.", "[Executed Action]",
             "== Current Round ==", "You are robot Bob", family.texts.task_context, "Your goal: put pink_polygon",
             "you can't all WAIT", family.describe(state), "PROCEED", "[Previous Chat]",
             "This previous response from [Chad] failed to parse!: 'EXECUTE\nNAME Chad ACTION WAIT'\n"
             "Response missing plan for robot Alice. Re-format to strictly follow [Action Output Instruction]!",
             "[Current Chat]\n[Alice]:\nI will WAIT. PROCEED", "You are Bob, your response is:"]
    positions = [prompt.find(part) for part in order]
    assert -1 not in positions, [p for p, i in zip(order, positions, strict=True) if i < 0]
    assert positions == sorted(positions)
    assert prompt.endswith("You are Bob, your response is:")


def test_dialog_last_call_asks_for_the_plan(cell_of) -> None:
    family, state = _state(cell_of, "pack_grocery")
    prompt = dialog_prompt(family, state, "Alice", last_call=True)
    assert "last call" in prompt.splitlines()[-1] and "EXECUTE" in prompt.splitlines()[-1]
    assert "Alice" in prompt.splitlines()[-1]


def test_failure_of_a_step_planned_elsewhere_becomes_environment_feedback() -> None:
    assert failure_feedback("- Goal Step:\n   - IK failed") == "[Environment Feedback]:\n- Goal Step:\n   - IK failed"
    block = validation_feedback(SORT_STEP, [Reason("rule", "Bob's ACTION must contain both PICK and PLACE")])
    assert failure_feedback(block) == block
    assert block.endswith("Task Constraints:\n faild, Bob's ACTION must contain both PICK and PLACE")
