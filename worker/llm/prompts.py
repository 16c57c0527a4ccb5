"""Prompt texts for the Central and the RoCo dialog planners (facts 11.2, 11.3) and the feedback messages of
facts 9.3, built from a family's PromptTexts and its scene description of the twin's current state."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from sim.families.family import Family
from sim.plan import Step
from sim.reasons import Reason
from sim.state import SceneState
from worker.wire import CHECK_HEADING, REACT_GUIDE

# Generic additions to the families' texts, so prompts carry what RoCoBench's do (facts 11.4 sizes).
OUTPUT_RULES = (
    "Write exactly one NAME <robot> ACTION <action> line per robot, every robot included, with the names used "
    "in the scene, and nothing else after EXECUTE.")
PATH_GUIDE = (
    "Each PATH lists the gripper positions between the current gripper position and the target of the "
    "action, in order, in world coordinates (x, y, z). The points must be evenly spaced: the distance from the "
    "current gripper position to the first point, between consecutive points, and from the last point to the "
    "target should be about equal. For example, a path from (0.00, 0.40, 0.50) to a target at (0.60, 0.40, "
    "0.50) should be [(0.12, 0.40, 0.50), (0.24, 0.40, 0.50), (0.36, 0.40, 0.50), (0.48, 0.40, 0.50)].\n"
    "Using [Environment Feedback]: if IK failed on a point, move that point closer to the robot or give a "
    "more feasible path; if a collision is detected at a waypoint, move the path away from the named objects "
    "or robots; if a collision is detected at the goal, choose another action, or WAIT; if the path must be "
    "more evenly spaced, make the distances between consecutive points equal; if a plan failed to execute, "
    "re-plan a path that stays clear of every other robot.")
CLOSING_CENTRAL = (
    "Reason about the task step-by-step, and find the best strategy to coordinate the robots. Propose a plan "
    "of exactly one action per robot for the current round. Check that each action follows the rules and is "
    "feasible for that robot. Use [Environment Feedback] to improve earlier plans. Your output must follow "
    "[Action Output Instruction] strictly. Your reasoning and final plan output are:")
DIALOG_RULES = (
    "Think step-by-step about the task and the others' replies. Carefully check and correct them if they made "
    "a mistake. Improve the plans using [Environment Feedback] if there is any. Be concise, do not repeat what "
    "others said. Tell the others your status and constraints. Propose exactly one action for yourself in the "
    "current round. End your response by either: 1) output PROCEED, if the plans need more discussion; 2) if "
    "everyone has proposed an action and agrees, output the final plan for every robot, starting with "
    "EXECUTE and following [Action Output Instruction] strictly.")
NOTHING_EXECUTED = "None: no plan passed the checks in this round."
EXAMPLE_HEADING = ("[Similar Task Plan]\nA plan that solved a similar task, round by round. Its scene differed from "
                   "this one: use it as an example, not as the answer.")
FAILED_EXECUTION = "Plans below failed to execute, improve them to avoid collision and smoothly reach the targets:"


@dataclass(frozen=True)
class RoundRecord:
    """A past round as prompts show it: its responses (central) or discussion (dialog), and the executed
    action lines ("Agent: action"); a step executed without an LLM has no chat, a failed round no action."""

    chat: tuple[str, ...]
    executed: tuple[str, ...]


def executed_lines(step: Step) -> tuple[str, ...]:
    return tuple(f"{agent}: {action.text()}" for agent, action in step.actions.items())


def output_instruction(family: Family) -> str:
    """RoCo's [Action Output Instruction] (facts 11.2), one for every family: the format, then its example."""
    line = "one line per robot"
    if family.path_mode:
        line += (f" with its action and a PATH of exactly {family.grammar.path_points} (x, y, z) gripper "
                 "positions")
    return (f"[Action Output Instruction]\nFirst output EXECUTE, then {line}:\nEXECUTE\n"
            f"{family.texts.output_example}")


def action_space(family: Family) -> str:
    t = family.texts
    parts = [t.action_options, output_instruction(family), OUTPUT_RULES]
    if family.path_mode:
        parts.append("\n".join(p for p in (t.path_instruction, PATH_GUIDE, t.path_notes) if p))
    return "\n\n".join(p for p in parts if p)


def history_block(history: Sequence[RoundRecord], chat_heading: str) -> str:
    """[History]: per round "== Round#i ==", its chat under `chat_heading` and [Executed Action]."""
    if not history:
        return ""
    out = ["[History]"]
    for i, record in enumerate(history, 1):
        out.append(f"== Round#{i} ==")
        if record.chat:
            out += [chat_heading, *record.chat]
        out += ["[Executed Action]", *(record.executed or [NOTHING_EXECUTED])]
    out.append("== Current Round ==")
    return "\n".join(out)


def example_block(steps: Sequence[Step]) -> str:
    """A similar solved task's plan, round by round, shown as an example (the ablation without the S-Planner:
    a hit still goes to the LLM, with the reference plan to go by)."""
    if not steps:
        return ""
    out = [EXAMPLE_HEADING]
    for i, step in enumerate(steps, 1):
        out += [f"Round#{i}:", *step.lines()]
    return "\n".join(out)


def failed_block(failed_plan: Sequence[str]) -> str:
    return "\n".join([FAILED_EXECUTION, *failed_plan]) if failed_plan else ""


def validation_feedback(step: Step, reasons: Sequence[Reason]) -> str:
    """The [Environment Feedback] block of a plan that parsed but did not pass validation or planning."""
    return "\n".join(["[Environment Feedback]:", "- Previous Plan:", *step.lines(), *(r.text() for r in reasons)])


def failure_feedback(text: str) -> str:
    """Why a step planned elsewhere (the S-Planner's) failed, as environment feedback."""
    return text if text.lstrip().startswith("[Environment Feedback]") else "[Environment Feedback]:\n" + text


def central_parse_feedback(reason: str, response: str) -> str:
    return (f"Parsing failed! {reason}\nPrevious response: {response.strip()}\n"
            "Re-format to strictly follow [Action Output Instruction]!")


def dialog_parse_feedback(agent: str, response: str, reason: str) -> str:
    return (f"This previous response from [{agent}] failed to parse!: '{response.strip()}'\n"
            f"{reason} Re-format to strictly follow [Action Output Instruction]!")


def chat_message(agent: str, text: str) -> str:
    return f"[{agent}]:\n{text.strip()}"


def central_prompt(family: Family, state: SceneState, history: Sequence[RoundRecord] = (),
                   feedback: Sequence[str] = (), failed_plan: Sequence[str] = (), example: str = "") -> str:
    """One planner that sees everything: task, action space, an example plan, history, scene, failed plans,
    feedback."""
    parts = [family.texts.task_context, action_space(family), example, history_block(history, "[Response History]"),
             family.describe(state), failed_block(failed_plan)]
    if feedback:
        parts.append("Previous Plans Require Improvement:\n" + "\n".join(feedback))
    parts.append(CLOSING_CENTRAL)
    return "\n\n".join(p for p in parts if p)


CHECK_RULES = (
    "Check only your own action against the task rules, your reach and the scene. If it is right, reply with "
    "the single word AGREE. If it is wrong or missing, reply DISAGREE and say in one sentence what is wrong and "
    "which action you should take instead.")


def check_prompt(family: Family, state: SceneState, agent: str, assigned: str) -> str:
    """HMAS-2: a robot's own agent checks the action the central planner gave it (its line, or none)."""
    return "\n\n".join([agent_prompt(family, state, agent).rsplit("\n\n", 1)[0], CHECK_HEADING,
                         f"The central planner assigned you, {agent}: {assigned or 'no action'}", CHECK_RULES,
                         f"You are {agent}. Your check is:"])


def react_prompt(family: Family, state: SceneState, history: Sequence[RoundRecord] = (),
                 feedback: Sequence[str] = (), failed_plan: Sequence[str] = (), previous: Sequence[str] = (),
                 example: str = "") -> str:
    """ReAct: one agent's Thought and Action, with this round's earlier Actions and their Observations."""
    parts = [family.texts.task_context, action_space(family), example, history_block(history, "[Response History]"),
             family.describe(state), failed_block(failed_plan), REACT_GUIDE]
    for i, said in enumerate(previous):
        parts.append(said.strip())
        if i < len(feedback):
            parts.append("Observation: " + feedback[i])
    parts.append("Thought:")
    return "\n\n".join(p for p in parts if p)


def agent_prompt(family: Family, state: SceneState, agent: str) -> str:
    """The second-person part of a dialog prompt: who the agent is, its goal, the scene, how to talk."""
    others = [a.name for a in family.agents if a.name != agent]
    intro = f"You are robot {agent}, working together with {', '.join(others)} in a team of {len(family.agents)}."
    goal = family.texts.agent_goals.get(agent)
    lines = [intro, family.texts.task_context]
    if goal:
        lines.append(f"Your goal: {goal}.")
    if family.texts.agent_note:  # a family's rule RoCoBench's agent prompts repeat (facts 11.2)
        lines.append(family.texts.agent_note)
    return "\n\n".join(["\n".join(lines), family.describe_for(state, agent), DIALOG_RULES])


def user_line(agent: str, last_call: bool) -> str:
    if last_call:
        return (f"You are {agent}. This is the last call of the discussion: integrate everyone's proposals and "
                "output the best plan for every robot now, starting with EXECUTE. Your response is:")
    return f"You are {agent}, your response is:"


def dialog_prompt(family: Family, state: SceneState, agent: str, *, history: Sequence[RoundRecord] = (),
                  failed_plan: Sequence[str] = (), previous_chat: Sequence[str] = (),
                  feedback: Sequence[str] = (), current_chat: Sequence[str] = (), last_call: bool = False,
                  example: str = "") -> str:
    """One agent's turn in the RoCo dialog: the whole prompt goes out as one system message."""
    parts = [action_space(family), example, history_block(history, "[Chat History]"), failed_block(failed_plan),
             agent_prompt(family, state, agent)]
    if previous_chat:
        parts.append("[Previous Chat]\n" + "\n".join(previous_chat))
    if feedback:
        parts.append("\n".join(feedback))
    parts.append("[Current Chat]\n" + "\n".join(current_chat) if current_chat else "[Current Chat]")
    parts.append(user_line(agent, last_call))
    return "\n\n".join(p for p in parts if p)
