"""What the feedback loop asks of an LLM planner: one attempt at the current round's plan, given what the
round has seen so far, and how that planner words a parse failure."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import ClassVar, Protocol

from sim.families.family import Family
from sim.state import SceneState
from worker.llm.client import ChatReply
from worker.llm.prompts import RoundRecord


class Chat(Protocol):
    """Anything that answers chat messages like ChatClient (the client, or a test's scripted LLM)."""

    def chat(self, messages: list[dict[str, str]], max_tokens: int, temperature: float = 0.0) -> ChatReply: ...


@dataclass(frozen=True)
class RoundView:
    """What a planner may show the LLM in one attempt of one round."""

    family: Family
    state: SceneState
    history: tuple[RoundRecord, ...] = ()
    failed_plan: tuple[str, ...] = ()  # action lines of a plan that failed to execute in the round before
    feedback: tuple[str, ...] = ()  # this round's feedback so far (S-Planner failure, parse, validation)
    previous_chat: tuple[str, ...] = ()  # this round's transcript of earlier attempts
    attempt: int = 0
    example: str = ""  # a similar solved task's plan to go by (prompts.example_block), or nothing


@dataclass
class Attempt:
    """The reply to parse (`speaker` said it in a dialog), the attempt's transcript and every call made."""

    reply: str
    transcript: list[str]
    speaker: str | None = None
    prompts: list[str] = field(default_factory=list)
    calls: list[ChatReply] = field(default_factory=list)


class Planner(ABC):
    name: ClassVar[str]
    max_tokens: int

    @abstractmethod
    def attempt(self, client: Chat, view: RoundView) -> Attempt:
        """Ask the LLM for a plan of the current round."""

    @abstractmethod
    def parse_feedback(self, attempt: Attempt, reason: str) -> str:
        """The feedback text that tells the LLM its last reply could not be parsed."""

    def _ask(self, client: Chat, prompt: str, attempt: Attempt, temperature: float = 0.0,
             max_tokens: int | None = None) -> str:
        """One call with the whole prompt as a single system message (facts 11.1), recorded in the attempt."""
        reply = client.chat([{"role": "system", "content": prompt}], max_tokens or self.max_tokens, temperature)
        attempt.prompts.append(prompt)
        attempt.calls.append(reply)
        return reply.text
