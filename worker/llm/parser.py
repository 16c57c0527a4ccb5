"""Reading an LLM reply in RoCoBench's output format (facts 8.1-8.4) into a Step, or a ParseFailure whose
reason is fed back to the LLM verbatim; garbage never raises."""

from __future__ import annotations

import re
from dataclasses import dataclass

from sim.families.family import Family
from sim.plan import WAIT, Action, Point, Step

# Dispatch priority of facts 8.1; a family's own verbs outside this list come last.
VERB_PRIORITY = ("PICK", "PLACE", "PUT", "OPEN", "SWEEP", "DUMP", "MOVE", WAIT)
_GROUP = re.compile(r"\(([^()]*)\)")
_NUMBER_JUNK = re.compile(r"[^0-9.\-]")
_WORD_JUNK = "*`'\",.;:!()[]{}<>"


@dataclass(frozen=True)
class ParseFailure:
    reason: str


def _keywords(family: Family) -> tuple[str, ...]:
    return ("NAME", "ACTION", "PATH") if family.path_mode else ("NAME", "ACTION")


def plan_body(text: str) -> str | None:
    """The text after the first EXECUTE, up to a second one if any."""
    parts = text.split("EXECUTE")
    return parts[1] if len(parts) > 1 else None


def _agent_of(line: str) -> str:
    name = line.split("NAME", 1)[1].split("ACTION", 1)[0]
    return name.strip().strip(_WORD_JUNK).strip()


def parse_path(text: str) -> tuple[Point, ...] | None:
    """Every parenthesised group of three numbers; None if there is none or a group is not (x, y, z)."""
    groups = _GROUP.findall(text)
    if not groups:
        return None
    points = []
    for g in groups:
        values = [_NUMBER_JUNK.sub("", v) for v in g.split(",")]
        if len(values) != 3:
            return None
        try:
            x, y, z = (float(v) for v in values)
        except ValueError:
            return None
        points.append((x, y, z))
    return tuple(points)


def _verb_order(family: Family) -> list[str]:
    return [v for v in VERB_PRIORITY if v in family.verbs] + [v for v in family.verbs if v not in VERB_PRIORITY]


ARITY = {WAIT: 0, "DUMP": 0, "PLACE": 2, "PUT": 2}  # words after the verb; every other verb takes one


def parse_action(family: Family, text: str, path: tuple[Point, ...] | None) -> Action | None:
    """One robot's action text (before PATH) dispatched by verb; None when it fits no verb's grammar.
    PICK ... PLACE ... is one action, except in path mode, where a PATH describes a single motion."""
    words = [w.strip(_WORD_JUNK) for w in text.split()]
    words = [w for w in words if w]

    def args(verb: str, n: int) -> list[str] | None:
        i = words.index(verb)
        out = words[i + 1:i + 1 + n]
        return out if len(out) == n and not set(out) & set(family.verbs) else None

    if "PICK" in words and "PLACE" in words and {"PICK", "PLACE"} <= set(family.verbs):
        obj, target = args("PICK", 1), args("PLACE", 1)
        if family.path_mode or obj is None or target is None:
            return None
        return Action("PICK", obj[0], target[0], path)
    for verb in _verb_order(family):
        if verb in words:
            got = args(verb, ARITY.get(verb, 1))
            if got is None:
                return None
            return Action(verb, *got, path=path)
    return None


def parse_reply(family: Family, text: str) -> Step | ParseFailure:
    """A reply's plan for every robot of the family, in agent order, or why it cannot be read."""
    if not isinstance(text, str):
        return ParseFailure("Response is empty.")
    body = plan_body(text)
    if body is None:
        return ParseFailure("Response does not contain EXECUTE.")
    keywords = _keywords(family)
    for kw in keywords:
        if kw not in body:
            return ParseFailure(f"Response does not contain {kw}.")
    agents = [a.name for a in family.agents]
    lines: dict[str, list[str]] = {}
    for line in body.splitlines():
        if "NAME" in line and "ACTION" in line.split("NAME", 1)[1]:
            lines.setdefault(_agent_of(line), []).append(line)
    for agent in agents:
        if agent not in lines:
            return ParseFailure(f"Response missing plan for robot {agent}.")
    if any(len(v) != 1 for v in lines.values()) or set(lines) != set(agents):
        return ParseFailure("Response must contain exactly one ACTION for each robot, and must contain all keywords: "
                            f"{list(keywords)}")
    actions: dict[str, Action] = {}
    for agent in agents:
        action_text = lines[agent][0].split("NAME", 1)[1].split("ACTION", 1)[1]
        path = None
        if family.path_mode:
            if "PATH" not in action_text:
                return ParseFailure(f"Response missing PATH for robot {agent}.")
            action_text, path_text = action_text.split("PATH", 1)
            path = parse_path(path_text)
            if path is None:
                return ParseFailure(f"{agent}'s PATH is missing or badly formatted, it must be a list of (x, y, z) "
                                    f"coordinates: {path_text.strip()[:120]}")
        elif "PATH" in action_text:
            action_text = action_text.split("PATH", 1)[0]
        action = parse_action(family, action_text, path)
        if action is None:
            return ParseFailure(f"Action {action_text.strip()} can't be parsed.")
        actions[agent] = action
    if family.path_mode and len({len(a.path or ()) for a in actions.values()}) > 1:
        return ParseFailure("Planned PATH must have exact same number of steps for all agents")
    return Step(actions)
