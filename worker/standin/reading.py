"""What the stand-in reads from a prompt: the family (by its task context), the scene, central or dialog
and who speaks, and whether this round already carries feedback."""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache

from sim.families import ALL, Family, load
from sim.state import SceneState
from worker.wire import AGENT_FEEDBACK, CHECK_HEADING, REACT_GUIDE

SCENE_HEADING = "[Scene description]"
CURRENT_ROUND = "== Current Round =="
FEEDBACK_MARKERS = ("[Environment Feedback]:\n", "failed to parse!", "Parsing failed!",
                    "Plans below failed to execute", AGENT_FEEDBACK)
# What an earlier attempt of the same round leaves in the prompt: a rejected plan, a parse failure, the agents'
# objections (HMAS-2). A continuation's opening feedback (why a step planned elsewhere failed) is none of them.
ATTEMPT_MARKERS = ("- Previous Plan:", "Parsing failed!", "failed to parse!", AGENT_FEEDBACK)
_ASSIGNED = re.compile(r"The central planner assigned you, (\w+): (.*)")
_SPEAKER = re.compile(r"You are (\w+)[,.] ")


@dataclass(frozen=True)
class PromptView:
    family: Family
    state: SceneState
    agent: str | None  # the dialog speaker; None for a central planner prompt
    feedback: bool  # the current round carries feedback of an earlier attempt (or a failed step)
    replan: bool  # dialog: an attempt after a failed one
    last_call: bool
    check: str | None = None  # HMAS-2: the action the agent is asked to check ("" for none)
    react: bool = False  # a ReAct prompt: the answer is a Thought, then an Action
    attempt: int = 0  # earlier attempts of this round the prompt shows
    specific: bool = False  # the latest feedback names a robot (and so what failed), not only "not complete"


@cache
def _family(name: str) -> Family:
    return load(name)


def find_family(prompt: str) -> Family:
    for name, cls in sorted(ALL.items()):
        if cls.texts.task_context in prompt:
            return _family(name)
    raise ValueError("no known task family's [Task Description] in the prompt")


def scene_text(prompt: str) -> str:
    """The last [Scene description] block, up to the next blank line."""
    start = prompt.rfind(SCENE_HEADING)
    if start < 0:
        raise ValueError("the prompt has no [Scene description]")
    end = prompt.find("\n\n", start)
    return prompt[start:end if end >= 0 else len(prompt)]


def _latest_feedback(current: str) -> str:
    """The last feedback block of the round, up to the next blank line, without the plan lines it quotes."""
    last = max((current.rfind(m) for m in FEEDBACK_MARKERS), default=-1)
    if last < 0:
        return ""
    end = current.find("\n\n", last)
    block = current[last:end if end >= 0 else len(current)]
    return "\n".join(line for line in block.splitlines() if not line.lstrip().startswith("NAME "))


def _names_a_robot(text: str, names: set[str]) -> bool:
    return any(re.search(rf"\b{re.escape(n)}\b", text) for n in names)


def read_prompt(prompt: str) -> PromptView:
    family = find_family(prompt)
    state = family.parse_description(scene_text(prompt))
    current = prompt.rsplit(CURRENT_ROUND, 1)[-1]
    names = {a.name for a in family.agents}
    speakers = [m for m in _SPEAKER.findall(current) if m in names]
    feedback = any(m in current for m in FEEDBACK_MARKERS)
    check = None
    if CHECK_HEADING in prompt and (m := _ASSIGNED.search(prompt)) is not None:
        check = "" if m.group(2).strip() == "no action" else m.group(2).strip()
    attempt = sum(current.count(m) for m in ATTEMPT_MARKERS)
    specific = _names_a_robot(_latest_feedback(current), names)
    return PromptView(family, state, speakers[-1] if speakers else None, feedback,
                      feedback or "[Previous Chat]" in current, "This is the last call" in current, check,
                      REACT_GUIDE.split("\n", 1)[0] in prompt, attempt, specific)
