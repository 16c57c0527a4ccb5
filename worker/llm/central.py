"""The Central planner: one LLM sees the whole scene and plans every robot's action in one call."""

from __future__ import annotations

from worker.llm.planner import Attempt, Chat, Planner, RoundView
from worker.llm.prompts import central_parse_feedback, central_prompt


class CentralPlanner(Planner):
    name = "central"

    def __init__(self, max_tokens: int = 1024, temperature: float = 0.0) -> None:
        self.max_tokens = max_tokens
        self.temperature = temperature

    def prompt(self, view: RoundView) -> str:
        return central_prompt(view.family, view.state, view.history, view.feedback, view.failed_plan, view.example)

    def attempt(self, client: Chat, view: RoundView) -> Attempt:
        attempt = Attempt("", [])
        attempt.reply = self._ask(client, self.prompt(view), attempt, self.temperature)
        attempt.transcript.append(attempt.reply)
        return attempt

    def parse_feedback(self, attempt: Attempt, reason: str) -> str:
        return central_parse_feedback(reason, attempt.reply)
