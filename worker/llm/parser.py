"""Reading an LLM reply in RoCoBench's output format (facts 8.1-8.4) into a Step, or a ParseFailure whose
reason is fed back to the LLM verbatim; garbage never raises. What a line may say is the family's Grammar."""

from __future__ import annotations

import re
from dataclasses import dataclass

from sim.families.family import Family
from sim.plan import Action, Point, Step

_GROUP = re.compile(r"\(([^()]*)\)")
_NUMBER_JUNK = re.compile(r"[^0-9.\-]")
_WORD_JUNK = "*`'\",.;:!()[]{}<>"


@dataclass(frozen=True)
class ParseFailure:
    reason: str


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


def parse_action(family: Family, text: str, path: tuple[Point, ...] | None) -> Action | None:
    """One robot's action text (before PATH) dispatched by verb; None when it fits no verb's grammar.
    The grammar's compound pair (PICK ... PLACE ...) is one action, except when its first verb carries a PATH,
    which describes a single motion."""
    grammar = family.grammar
    words = [w.strip(_WORD_JUNK) for w in text.split()]
    words = [w for w in words if w]

    def args(verb: str, n: int) -> list[str] | None:
        i = words.index(verb)
        out = words[i + 1:i + 1 + n]
        return out if len(out) == n and not set(out) & set(grammar.verbs) else None

    pair = grammar.compound
    if pair is not None and set(pair) <= set(words) and set(pair) <= set(grammar.verbs):
        obj, target = args(pair[0], 1), args(pair[1], 1)
        if grammar.takes_path(pair[0]) or obj is None or target is None:
            return None
        return Action(pair[0], obj[0], target[0], path)
    for verb in grammar.order():
        if verb in words:
            got = args(verb, grammar.words_after(verb))
            if got is None:
                return None
            return Action(verb, got[0] if got else None, got[1] if len(got) > 1 else None, path)
    return None


def parse_reply(family: Family, text: str) -> Step | ParseFailure:
    """A reply's plan for every robot of the family, in agent order, or why it cannot be read."""
    if not isinstance(text, str):
        return ParseFailure("Response is empty.")
    body = plan_body(text)
    if body is None:
        return ParseFailure("Response does not contain EXECUTE.")
    grammar = family.grammar
    keywords = grammar.keywords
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
        if "PATH" in action_text:
            action_text, path_text = action_text.split("PATH", 1)
            if grammar.path_verbs:
                path = parse_path(path_text)
                if path is None:
                    return ParseFailure(f"{agent}'s PATH is missing or badly formatted, it must be a list of (x, y, z) "
                                        f"coordinates: {path_text.strip()[:120]}")
        elif grammar.every_verb_takes_path:
            return ParseFailure(f"Response missing PATH for robot {agent}.")
        action = parse_action(family, action_text, path)
        if action is None:
            return ParseFailure(f"Action {action_text.strip()} can't be parsed.")
        if grammar.takes_path(action.verb) and action.path is None:
            return ParseFailure(f"Response missing PATH for robot {agent}.")
        if not grammar.takes_path(action.verb) and action.path is not None:
            action = Action(action.verb, action.obj, action.target)
        actions[agent] = action
    if len({len(a.path) for a in actions.values() if a.path is not None}) > 1:
        return ParseFailure("Planned PATH must have exact same number of steps for all agents")
    return Step(actions)
