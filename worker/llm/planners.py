"""The LLM planners by name."""

from __future__ import annotations

from worker.llm.central import CentralPlanner
from worker.llm.planner import Planner
from worker.llm.roco import RoCoPlanner

PLANNERS: dict[str, type[Planner]] = {"central": CentralPlanner, "roco": RoCoPlanner}

__all__ = ["PLANNERS", "CentralPlanner", "Planner", "RoCoPlanner"]
