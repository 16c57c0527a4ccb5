"""A paper run stopped on one machine goes on on another that has only its log (clients/carry.py): the warm
cache is filled again and must come out as the lost one did, the arm that was cut runs again from its start on a
copy of it, plain's finished tasks stay, and the run ends with the results of an uninterrupted one."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import create_engine, func, select

from clients.carry import FORGOTTEN, forget_lost
from clients.embedded import DB_NAME, KeptStores
from clients.paper import run_paper
from clients.runlog import RunLog
from tests.clients.runs import Stop, rows, services, stopping_log
from worker.storage.models import JobRow

PARAMS = {"families": ["sort_cubes"], "tasks": 1, "warm": 2, "planners": ["central"]}  # plain and MeCo, S1-S3
StoppingLog = stopping_log(lambda kind, key: kind == "submitted" and key[0] == "task" and key[2] == "similar"
                           and key[-1] == "meco")  # MeCo's S2 task submitted, its S1 task done


def _run(folder: Path, standin_url: str, log: RunLog) -> dict[str, Any]:
    path, service = services(folder, standin_url)
    return run_paper(service, PARAMS["families"], PARAMS["tasks"], PARAMS["warm"], PARAMS["planners"],
                     progress=False, protocol="deployed", log=log, fill="expert",
                     stores=lambda p: KeptStores(service, path, f"{p}-warm", f"{p}-"),
                     present=lambda name: (folder / name / DB_NAME).exists())


def _tasks_run(db: Path, planner: str) -> int:
    with create_engine(f"sqlite:///{db}").connect() as c:
        return c.execute(select(func.count()).select_from(JobRow)
                         .where(JobRow.kind == "task", JobRow.planner == planner)).scalar_one()


def test_a_run_carried_with_its_log_only_ends_as_an_uninterrupted_one(tmp_path, standin_url) -> None:
    whole = _run(tmp_path / "whole", standin_url, RunLog(tmp_path / "whole.jsonl", PARAMS))
    with pytest.raises(Stop):
        _run(tmp_path / "cut", standin_url, StoppingLog(tmp_path / "cut.jsonl", PARAMS))
    cut = RunLog(tmp_path / "cut.jsonl", PARAMS, resume=True).scope("central")
    plain_done = sum(1 for k, _ in cut.items("done") if k[0] == "task" and k[-1] == "plain")
    assert cut.get("done", "task", "sort_cubes", "random", 0, "meco") is not None  # MeCo's S1 task had ended
    assert all("plan" not in v for _, v in cut.items("done"))  # the log keeps outcomes, not plans

    shutil.copyfile(tmp_path / "cut.jsonl", tmp_path / "carried.jsonl")  # another machine: the log, no store
    log = RunLog(tmp_path / "carried.jsonl", PARAMS, resume=True)
    carried = _run(tmp_path / "carried", standin_url, log)

    done, want = rows(carried["runs"]["central"]["tasks"]), rows(whole["runs"]["central"]["tasks"])
    assert carried["complete"] and len(want) == 6 and done == want
    assert carried["runs"]["central"]["warm"] == whole["runs"]["central"]["warm"]
    mine = log.scope("central")
    assert mine.get(FORGOTTEN, "", "sort_cubes") == mine.get("warmed", "", "sort_cubes")  # filled again, the same
    here = tmp_path / "carried"
    assert _tasks_run(here / "central-warm" / DB_NAME, "expert") == whole["runs"]["central"]["warm"][
        "sort_cubes"]["tried"]
    assert _tasks_run(here / "central-warm" / DB_NAME, "central") == 3 - plain_done  # plain's finished ones stay
    assert _tasks_run(here / "central-meco" / DB_NAME, "central") == 3  # the cut arm, again from its start


def test_what_a_carried_log_forgets_and_keeps() -> None:
    log = RunLog()
    log.put("warm-batch", "", "sort_cubes", 0, value=[10000, 10002])
    for s in (10000, 10001):
        log.put("done", "warm", "", "sort_cubes", s, value={"status": "succeeded"})
    log.put("warmed", "", "sort_cubes", value={"tried": 2})
    log.put("scenario", "sort_cubes", "random", 0, value={"made": {}})
    log.put("done", "warm", "no-selective", "sort_cubes", 10000, value={})  # an own-cache arm's warm-up
    log.put("warmed", "no-selective", "sort_cubes", value={"tried": 1})
    for method in ("plain", "meco", "no-splanner", "no-selective"):
        log.put("done", "task", "sort_cubes", "random", 0, method, value={})
    log.put("submitted", "task", "sort_cubes", "random", 1, "plain", value="gone")  # on the lost warm service
    log.put("after", "meco", "sort_cubes", value=3)  # meco finished; no-splanner and no-selective did not
    said = forget_lost(log, True, True, ["meco", "no-splanner", "no-selective"], ["sort_cubes"])
    assert log.get("warmed", "", "sort_cubes") is None and log.get(FORGOTTEN, "", "sort_cubes") == {"tried": 2}
    assert log.get("warm-batch", "", "sort_cubes", 0) is None and not log.items("submitted")
    assert log.get("scenario", "sort_cubes", "random", 0) == {"made": {}}  # made on an equal store: kept
    kept = {k[-1] for k, _ in log.items("done") if k[0] == "task"}
    assert kept == {"plain", "meco"}  # plain's finished task and the finished arm's stay
    assert not [k for k, _ in log.items("done") if k[0] == "warm"]
    assert log.get(FORGOTTEN, "no-selective", "sort_cubes") == {"tried": 1}
    assert log.get("after", "meco", "sort_cubes") == 3
    assert "no-splanner: runs again from its start" in said and "no-selective: runs again from its start" in said
