"""The deployed protocol's arms meet the warm cache as a copy of the warm service's store (cli.stores
KeptStores) instead of an export and an import that re-validates every entry: the same tasks end the same way.
The warm-up here is the expert's (planner "expert"): no LLM call fills the cache."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from sqlalchemy import create_engine, func, select

from cli.stores import KEPT, KeptStores
from clients.bench import run_bench
from tests.clients.runs import rows, services
from worker.storage.models import JobRow
from worker.storage.settings import DB_NAME


def _run(folder: Path, standin_url: str, copies: bool) -> dict[str, Any]:
    path, service = services(folder, standin_url)
    stores = KeptStores(service, path, "warm") if copies else None
    with service("warm") as client:
        return run_bench(client, ["sort_cubes"], ["S2"], 2, 2, concurrency=2, progress=False,
                         own_cache=service, protocol="deployed", fill="expert",
                         stores=stores)


def _jobs(db: Path, kind: str) -> int:
    with create_engine(f"sqlite:///{db}").connect() as c:
        return c.execute(select(func.count()).select_from(JobRow).where(JobRow.kind == kind)).scalar_one()


def test_arms_on_copies_of_the_warm_store_end_as_on_imports(tmp_path, standin_url) -> None:
    imported = _run(tmp_path / "imported", standin_url, copies=False)
    copied = _run(tmp_path / "copied", standin_url, copies=True)

    assert len(copied["tasks"]) == 4 and rows(copied["tasks"]) == rows(imported["tasks"])
    assert copied["warm"] == imported["warm"] and copied["fill"] == "expert"
    held = imported["copies"]["meco"]["sort_cubes"]  # the arm held the warm cache, all of it
    assert copied["copies"]["meco"]["sort_cubes"]["copied"] == held["imported"] >= 2 and not held["refused"]
    assert _jobs(tmp_path / "imported" / "meco" / DB_NAME, "import") == 1
    assert _jobs(tmp_path / "copied" / "meco" / DB_NAME, "import") == 0
    # the copy is of the warm store before plain ran on it: no plain task came along
    assert _jobs(tmp_path / "copied" / "meco" / DB_NAME, "task") == \
        _jobs(tmp_path / "copied" / ("warm" + KEPT) / DB_NAME, "task") + 2
    with create_engine(f"sqlite:///{tmp_path / 'copied' / 'warm' / DB_NAME}").connect() as c:
        by = dict(c.execute(select(JobRow.planner, func.sum(JobRow.llm_calls)).where(JobRow.kind == "task")
                            .group_by(JobRow.planner)).all())
    assert by["expert"] == 0 and by["central"] > 0  # the warm-up is the expert's, plain the LLM's
