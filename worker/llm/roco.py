"""The RoCo dialog planner: one LLM agent per robot, speaking in the family's agent order, until a message
holds EXECUTE and everyone has spoken (or at once on a re-plan attempt), at most `max_calls` calls."""

from __future__ import annotations

from worker.llm.planner import Attempt, Chat, Planner, RoundView
from worker.llm.prompts import chat_message, dialog_parse_feedback, dialog_prompt


class RoCoPlanner(Planner):
    name = "roco"

    def __init__(self, max_tokens: int = 512, max_calls: int = 10, temperature: float = 0.0) -> None:
        self.max_tokens = max_tokens
        self.max_calls = max_calls
        self.temperature = temperature

    def attempt(self, client: Chat, view: RoundView) -> Attempt:
        agents = [a.name for a in view.family.agents]
        attempt = Attempt("", [])
        spoken: set[str] = set()
        for call in range(self.max_calls):
            agent = agents[call % len(agents)]
            prompt = dialog_prompt(view.family, view.state, agent, history=view.history,
                                   failed_plan=view.failed_plan, previous_chat=view.previous_chat,
                                   feedback=view.feedback, current_chat=attempt.transcript,
                                   last_call=call == self.max_calls - 1, example=view.example)
            text = self._ask(client, prompt, attempt, self.temperature)
            attempt.transcript.append(chat_message(agent, text))
            attempt.reply, attempt.speaker = text, agent
            spoken.add(agent)
            if "EXECUTE" in text and (view.attempt > 0 or spoken == set(agents)):
                break
        return attempt

    def parse_feedback(self, attempt: Attempt, reason: str) -> str:
        return dialog_parse_feedback(attempt.speaker or "", attempt.reply, reason)
