"""The ReAct planner (Yao et al., "ReAct: synergizing reasoning and acting in language models", the paper's
section 5.1): one agent writes a Thought and an Action; the twin's feedback on the Action comes back as its
Observation, and the next Thought and Action of the round see every earlier one."""

from __future__ import annotations

from worker.llm.planner import Attempt, Chat, Planner, RoundView
from worker.llm.prompts import central_parse_feedback, react_prompt


class ReActPlanner(Planner):
    name = "react"

    def __init__(self, max_tokens: int = 1024, temperature: float = 0.0) -> None:
        self.max_tokens = max_tokens
        self.temperature = temperature

    def attempt(self, client: Chat, view: RoundView) -> Attempt:
        prompt = react_prompt(view.family, view.state, view.history, view.feedback, view.failed_plan,
                              view.previous_chat, view.example)
        attempt = Attempt("", [])
        attempt.reply = self._ask(client, prompt, attempt, self.temperature)
        attempt.transcript.append(attempt.reply)
        return attempt

    def parse_feedback(self, attempt: Attempt, reason: str) -> str:
        return central_parse_feedback(reason, attempt.reply)
