"""MeCoBench scenarios generated against the live cache (the benchmark client uses them)."""

from __future__ import annotations

from fastapi import APIRouter, Depends

from service.deps import RuntimeDep, require_submit
from service.public import TaskSpecPublic
from service.schemas import ScenarioCreate
from sim.families import load
from sim.runner import Cell
from worker.scenarios import scenario

router = APIRouter(prefix="/v1/scenarios", tags=["scenarios"], dependencies=[Depends(require_submit)])


@router.post("", response_model=TaskSpecPublic)
def make_scenario(body: ScenarioCreate, rt: RuntimeDep) -> TaskSpecPublic:
    """A random, similar (to a cached task) or dissimilar (to every cached task) task, ready to submit."""
    with rt.cell_lock:
        cell = rt.cells.get(body.family) or rt.cells.setdefault(body.family, Cell(load(body.family)))
        spec = scenario(cell, rt.store, body.mode, body.seed)
    raw = spec.to_dict()
    raw.pop("scene_seed", None)
    return TaskSpecPublic.model_validate(raw)
