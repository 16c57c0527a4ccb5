"""A benchmark stopped in mid-run continues where it stopped (`--resume`), on the same machine or on another that
has only its log (clients/carry.py), and ends with the results of an uninterrupted run. On the same machine the
log's finished tasks are read back and the task it saw submitted is waited for, so nothing runs twice; on
another, the warm cache is filled again and must come out as the lost one did, the arm that was cut runs again
from its start on a copy of it, and plain's finished tasks stay."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import create_engine, func, select

from cli.stores import KeptStores
from clients.carry import FORGOTTEN
from clients.paper import run_paper
from clients.runlog import RunLog, RunLogError
from tests.clients.runs import Stop, rows, services, stopping_log
from worker.storage.models import JobRow
from worker.storage.settings import DB_NAME

PARAMS = {"families": ["sort_cubes"], "tasks": 1, "warm": 2, "planners": ["central"]}  # plain and MeCo, S1-S3
QUICK = {"job_lease_s": 2.0, "sweep_interval_s": 0.5}  # a job the stop left running is put back at once
# the stop: the moment MeCo's S2 task has been submitted (before it is waited for; its S1 task has ended)
StoppingLog = stopping_log(lambda kind, key: kind == "submitted" and key[0] == "task" and key[2] == "similar"
                           and key[-1] == "meco")


def _run(folder: Path, standin_url: str, log: RunLog) -> dict[str, Any]:
    path, service = services(folder, standin_url, **QUICK)
    out = run_paper(service, PARAMS["families"], PARAMS["tasks"], PARAMS["warm"], PARAMS["planners"],
                    progress=False, protocol="deployed", log=log, fill="expert",
                    stores=lambda p: KeptStores(service, path, f"{p}-warm", f"{p}-"),
                    present=lambda name: (folder / name / DB_NAME).exists())
    return out["runs"]["central"] | {"complete": out["complete"]}


def _tasks_run(db: Path, planner: str) -> int:
    with create_engine(f"sqlite:///{db}").connect() as c:
        return c.execute(select(func.count()).select_from(JobRow)
                         .where(JobRow.kind == "task", JobRow.planner == planner)).scalar_one()


def _same_results(run: dict[str, Any], whole: dict[str, Any]) -> None:
    assert run["complete"] and rows(run["tasks"]) == rows(whole["tasks"])
    assert run["warm"] == whole["warm"]
    assert [{k: v for k, v in r.items() if "time" not in k} for r in run["results"]] == \
        [{k: v for k, v in r.items() if "time" not in k} for r in whole["results"]]


def test_a_stopped_run_resumed_here_or_elsewhere_ends_as_an_uninterrupted_one(tmp_path, standin_url) -> None:
    whole = _run(tmp_path / "whole", standin_url, RunLog(tmp_path / "whole.jsonl", PARAMS))
    assert whole["complete"] and len(whole["tasks"]) == 6
    with pytest.raises(Stop):
        _run(tmp_path / "cut", standin_url, StoppingLog(tmp_path / "cut.jsonl", PARAMS))
    shutil.copyfile(tmp_path / "cut.jsonl", tmp_path / "carried.jsonl")  # another machine: the log, no store
    with pytest.raises(RunLogError, match="--resume"):  # a new run over a kept one is refused
        RunLog(tmp_path / "cut.jsonl", PARAMS)
    with pytest.raises(RunLogError, match="other parameters"):
        RunLog(tmp_path / "cut.jsonl", {**PARAMS, "tasks": 3}, resume=True)

    log = RunLog(tmp_path / "cut.jsonl", PARAMS, resume=True)
    mine = log.scope("central")
    (pending,) = [k for k, _ in mine.items("submitted") if mine.get("done", *k) is None and k[-1] == "meco"]
    plain_done = sum(1 for k, _ in mine.items("done") if k[0] == "task" and k[-1] == "plain")
    assert all("plan" not in v for _, v in mine.items("done"))  # the log keeps outcomes, not plans
    partial = run_paper(None, PARAMS["families"], PARAMS["tasks"], PARAMS["warm"], PARAMS["planners"],
                        protocol="deployed", log=log, report_only=True, fill="expert")["runs"]["central"]
    meco = {r["scenario"]: r["tasks"] for r in partial["results"] if r["method"] == "meco"}
    assert not partial["complete"] and meco == {"random": 1, "similar": 0, "dissimilar": 0}  # each row its count

    here = _run(tmp_path / "cut", standin_url, log)  # the same machine: its stores are there
    _same_results(here, whole)
    assert mine.get("done", *pending) is not None
    for name, planner in (("central-warm", "expert"), ("central-warm", "central"), ("central-meco", "central")):
        assert _tasks_run(tmp_path / "cut" / name / DB_NAME, planner) == \
            _tasks_run(tmp_path / "whole" / name / DB_NAME, planner), name  # nothing ran twice

    carried_log = RunLog(tmp_path / "carried.jsonl", PARAMS, resume=True)
    there = _run(tmp_path / "carried", standin_url, carried_log)  # another machine: the log alone
    _same_results(there, whole)
    moved = carried_log.scope("central")
    assert moved.get(FORGOTTEN, "", "sort_cubes") == moved.get("warmed", "", "sort_cubes")  # filled again, the same
    new = tmp_path / "carried"
    assert _tasks_run(new / "central-warm" / DB_NAME, "expert") == whole["warm"]["sort_cubes"]["tried"]
    assert _tasks_run(new / "central-warm" / DB_NAME, "central") == 3 - plain_done  # plain's finished ones stay
    assert _tasks_run(new / "central-meco" / DB_NAME, "central") == 3  # the cut arm, again from its start
