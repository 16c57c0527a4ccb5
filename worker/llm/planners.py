"""The LLM planners by name."""

from __future__ import annotations

from worker.llm.central import CentralPlanner
from worker.llm.hmas2 import HMAS2Planner
from worker.llm.planner import Planner
from worker.llm.react import ReActPlanner
from worker.llm.roco import RoCoPlanner

PLANNERS: dict[str, type[Planner]] = {"central": CentralPlanner, "roco": RoCoPlanner, "hmas2": HMAS2Planner,
                                      "react": ReActPlanner}

__all__ = ["PLANNERS", "CentralPlanner", "HMAS2Planner", "Planner", "ReActPlanner", "RoCoPlanner"]
