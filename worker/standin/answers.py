"""How the stand-in words its replies: a Central plan (short reasoning, then EXECUTE and the plan lines),
a dialog proposal ending in PROCEED, or a dialog turn that closes with the full plan."""

from __future__ import annotations

from sim.plan import WAIT, Action, Step


def _short(action: Action) -> str:
    """The action without its PATH."""
    return Action(action.verb, action.obj, action.target).text()


def _sentence(agent: str, action: Action) -> str:
    if action.verb == WAIT:
        return f"{agent} has nothing useful to do this round and waits."
    what = {"PICK": "picks up", "PLACE": "places"}.get(action.verb, action.verb.lower())
    if action.verb == "PICK" and action.target:
        return f"{agent} can reach {action.obj}, so {agent} picks it up and places it on {action.target}."
    where = f" into {action.target}" if action.target else ""
    via = " along a smooth, evenly spaced PATH" if action.path else ""
    return f"{agent} {what} {action.obj}{where}{via}."


def plan_lines(step: Step, omit: str | None = None) -> list[str]:
    return [line for agent, line in zip(step.actions, step.lines(), strict=True) if agent != omit]


def central_answer(step: Step, omit: str | None = None, feedback: bool = False) -> str:
    opening = ("The previous plan was rejected; taking the feedback into account, here is a new plan."
               if feedback else "Let's look at what each robot can do from the current scene.")
    reasoning = " ".join(_sentence(a, act) for a, act in step.actions.items())
    return "\n".join([opening, reasoning, "EXECUTE", *plan_lines(step, omit)])


def proposal(agent: str, step: Step) -> str:
    action = step.actions[agent]
    if action.verb == WAIT:
        return f"I am {agent}. I have nothing useful to do this round, so I will WAIT. PROCEED"
    return f"I am {agent}. {_sentence(agent, action)} My action: {_short(action)}. PROCEED"


def final_turn(agent: str, step: Step, omit: str | None = None) -> str:
    mine = _short(step.actions[agent])
    return "\n".join([f"I am {agent}. I agree with the proposals; I will {mine}. Here is our plan.", "EXECUTE",
                      *plan_lines(step, omit)])
