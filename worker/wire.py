"""What the LLM client and the offline stand-in agree on, below both so that neither imports the other: the
usage field the stand-in reports its modelled latency in, and the prompt markers the stand-in reads (the texts
are the LLM layer's, worker/llm/prompts.py, written here once)."""

from __future__ import annotations

LATENCY_KEY = "modelled_latency_s"  # the usage field the stand-in reports it in (no real backend has it)

CHECK_HEADING = "[Assignment Check]"
AGENT_FEEDBACK = "[Agent Feedback]:"
REACT_GUIDE = (
    "[ReAct]\nAnswer in two parts. First 'Thought:' and your reasoning about the scene, the rules and any "
    "Observation below. Then 'Action:' and the plan, starting with EXECUTE and following [Action Output "
    "Instruction] strictly. After each Action you will see an Observation: the environment's feedback.")
