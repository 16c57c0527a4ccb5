"""The LLM planners by name."""

from __future__ import annotations

from sim.names import LLM_PLANNERS
from worker.llm.central import CentralPlanner
from worker.llm.hmas2 import HMAS2Planner
from worker.llm.planner import Planner
from worker.llm.react import ReActPlanner
from worker.llm.roco import RoCoPlanner

PLANNERS: dict[str, type[Planner]] = dict(zip(LLM_PLANNERS, (CentralPlanner, RoCoPlanner, HMAS2Planner,
                                                            ReActPlanner), strict=True))

__all__ = ["PLANNERS", "CentralPlanner", "HMAS2Planner", "Planner", "ReActPlanner", "RoCoPlanner"]
