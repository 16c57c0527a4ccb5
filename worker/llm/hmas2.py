"""The HMAS-2 planner (Chen et al., "Scalable multi-robot collaboration with large language models", the
paper's section 5.1): a central LLM proposes every robot's action; each robot's own LLM agent checks its
assignment and gives feedback; if any agent objects, the central planner re-plans once with that feedback."""

from __future__ import annotations

from worker.llm.parser import ParseFailure, parse_reply
from worker.llm.planner import Attempt, Chat, Planner, RoundView
from worker.llm.prompts import central_parse_feedback, central_prompt, chat_message, check_prompt
from worker.wire import AGENT_FEEDBACK


class HMAS2Planner(Planner):
    name = "hmas2"

    def __init__(self, max_tokens: int = 1024, check_tokens: int = 256, temperature: float = 0.0) -> None:
        self.max_tokens = max_tokens
        self.check_tokens = check_tokens
        self.temperature = temperature

    def attempt(self, client: Chat, view: RoundView) -> Attempt:
        attempt = Attempt("", [])
        ask = (view.family, view.state, view.history)
        attempt.reply = self._ask(client, central_prompt(*ask, view.feedback, view.failed_plan, view.example),
                                  attempt, self.temperature)
        attempt.transcript.append(attempt.reply)
        step = parse_reply(view.family, attempt.reply)
        if isinstance(step, ParseFailure):
            return attempt  # the loop words the parse feedback; nothing to check yet
        objections = []
        for agent in (a.name for a in view.family.agents):
            assigned = step.actions[agent].text() if agent in step.actions else ""
            said = self._ask(client, check_prompt(view.family, view.state, agent, assigned), attempt,
                             self.temperature, self.check_tokens)
            attempt.transcript.append(chat_message(agent, said))
            if "DISAGREE" in said or "AGREE" not in said:
                objections.append(f"{agent}: {said.strip()}")
        if objections:
            feedback = (*view.feedback, "\n".join([AGENT_FEEDBACK, "Proposed plan:", *step.lines(), *objections]))
            attempt.reply = self._ask(client, central_prompt(*ask, feedback, view.failed_plan, view.example),
                                      attempt, self.temperature)
            attempt.transcript.append(attempt.reply)
        return attempt

    def parse_feedback(self, attempt: Attempt, reason: str) -> str:
        return central_parse_feedback(reason, attempt.reply)
