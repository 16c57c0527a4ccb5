"""One table of names (sim/names.py): the served OpenAPI schema's enums are its planners, ablations, scenario modes,
sources and statuses, the engine's planners and ablations are its, and the error codes are ErrorCode's."""

from __future__ import annotations

from service.app import create_app
from sim import names
from sim.errors import ErrorCode
from worker.llm.planners import PLANNERS

SCHEMA = create_app().openapi()["components"]["schemas"]


def _enum(model: str, field: str) -> list[str]:
    prop = SCHEMA[model]["properties"][field]
    options = [SCHEMA[o["$ref"].split("/")[-1]] if "$ref" in o else o for o in prop.get("anyOf", [prop])]
    return next(o["enum"] for o in options if "enum" in o)


def test_the_served_enums_are_the_table() -> None:
    assert _enum("TaskCreate", "planner") == list(names.PLANNERS)
    assert _enum("TaskCreate", "ablation") == list(names.ABLATIONS)
    assert _enum("ScenarioCreate", "mode") == [*names.SCENARIO_MODES, *names.SCENARIO_ALIASES]
    assert _enum("TaskPublic", "source") == list(names.SOURCES)
    assert _enum("TaskPublic", "status") == list(names.STATUSES)
    assert _enum("ErrorPublic", "code") == [c.value for c in ErrorCode]


def test_the_engine_plans_with_the_tables_planners() -> None:
    assert tuple(PLANNERS) == names.LLM_PLANNERS and names.EXPERT not in PLANNERS
    assert set(names.SCENARIO_ALIASES.values()) <= set(names.SCENARIO_MODES)
