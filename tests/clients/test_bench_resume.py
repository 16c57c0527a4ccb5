"""A benchmark stopped in mid-run continues where it stopped (`--resume`): the log's finished tasks are read back,
the task it saw submitted is waited for, and the resumed run ends with the results of an uninterrupted one."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import create_engine, func, select

from clients.bench import method_order, results_of, run_bench
from clients.runlog import RunLog, RunLogError
from clients.sdk import MeCoClient
from tests.clients.runs import Stop, rows, stopping_log
from tests.embedded import running_service
from worker.storage.models import JobRow

PARAMS = {"families": ["sort_cubes"], "scenarios": ["S2"], "tasks": 2, "warm": 2, "protocol": "deployed",
          "ablations": ["no-splanner"]}  # two arms: they run side by side, each on a service of its own
# a stop in mid-run, the moment MeCo's first task has been submitted (before it is waited for)
StoppingLog = stopping_log(lambda kind, key: kind == "submitted" and key[0] == "task" and key[-1] == "meco")


def _run(folder: Path, standin_url: str, log: RunLog) -> dict[str, Any]:
    quick = {"job_lease_s": 2.0, "sweep_interval_s": 0.5}  # a job the stop left running is put back at once

    @contextmanager
    def own_cache(name: str):
        with running_service(folder / name, standin_url, **quick) as svc, MeCoClient(svc.url, svc.admin_key) as c:
            yield c

    with running_service(folder / "warm", standin_url, local_workers=2, **quick) as svc, \
            MeCoClient(svc.url, svc.admin_key) as client:
        return run_bench(client, PARAMS["families"], PARAMS["scenarios"], PARAMS["tasks"], PARAMS["warm"],
                         concurrency=2, progress=False, ablations=tuple(PARAMS["ablations"]), own_cache=own_cache,
                         protocol="deployed", log=log)


def _tasks_run(db: Path) -> int:
    with create_engine(f"sqlite:///{db}").connect() as c:
        return c.execute(select(func.count()).select_from(JobRow).where(JobRow.kind == "task")).scalar_one()


def test_a_stopped_run_resumed_ends_as_an_uninterrupted_one(tmp_path, standin_url) -> None:
    whole = _run(tmp_path / "whole", standin_url, RunLog(tmp_path / "whole.jsonl", PARAMS))
    with pytest.raises(Stop):
        _run(tmp_path / "cut", standin_url, StoppingLog(tmp_path / "cut.jsonl", PARAMS))
    with pytest.raises(RunLogError, match="--resume"):  # a new run over a kept one is refused
        RunLog(tmp_path / "cut.jsonl", PARAMS)
    with pytest.raises(RunLogError, match="other parameters"):
        RunLog(tmp_path / "cut.jsonl", {**PARAMS, "tasks": 3}, resume=True)
    log = RunLog(tmp_path / "cut.jsonl", PARAMS, resume=True)
    (pending,) = [k for k, _ in log.items("submitted") if log.get("done", *k) is None]  # the stop left one
    partial = results_of(log, PARAMS["families"], ["similar"], PARAMS["tasks"], "central",
                         method_order("deployed", ("no-splanner",)))  # a stopped run's: each row says what it has
    assert [(r["method"], r["tasks"]) for r in partial["results"]][:2] == [("plain", 2), ("meco", 0)]
    assert not partial["complete"] and whole["complete"]
    resumed = _run(tmp_path / "cut", standin_url, log)

    assert len(whole["tasks"]) == 6 and rows(resumed["tasks"]) == rows(whole["tasks"])
    assert resumed["warm"] == whole["warm"] and resumed["copies"] == whole["copies"]
    assert [{k: v for k, v in r.items() if "time" not in k} for r in resumed["results"]] == \
        [{k: v for k, v in r.items() if "time" not in k} for r in whole["results"]]
    assert log.get("done", *pending) is not None
    for arm in ("warm", "meco", "no-splanner"):  # nothing ran twice: each service ran the uninterrupted one's count
        assert _tasks_run(tmp_path / "cut" / arm / "meco.db") == _tasks_run(tmp_path / "whole" / arm / "meco.db")
