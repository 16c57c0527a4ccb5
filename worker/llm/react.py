"""The ReAct planner (Yao et al., "ReAct: synergizing reasoning and acting in language models", the paper's
section 5.1): one agent writes a Thought and an Action; the twin's feedback on the Action comes back as its
Observation, and the next Thought and Action of the round see every earlier one. It asks as the Central
planner does, one call per attempt, with a prompt of its own."""

from __future__ import annotations

from worker.llm.central import CentralPlanner
from worker.llm.planner import RoundView
from worker.llm.prompts import react_prompt


class ReActPlanner(CentralPlanner):
    name = "react"

    def prompt(self, view: RoundView) -> str:
        return react_prompt(view.family, view.state, view.history, view.feedback, view.failed_plan,
                            view.previous_chat, view.example)
