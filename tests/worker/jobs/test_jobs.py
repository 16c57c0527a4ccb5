"""Running jobs against a real SQLite database, the real engine and a stand-in that never errs: each kind of job
commits its outcome once, a stale attempt can no longer write, and a miss's global search runs after the
answer is committed."""

from __future__ import annotations

import time

import pytest
from sqlalchemy import update

from service.crud import create_job, create_scenario, create_validation
from service.schemas import ScenarioCreate, TaskCreate, ValidationCreate
from service.security import Caller
from worker.jobs.lease import claim, fenced
from worker.jobs.run import build_context, llm_client, run_job
from worker.standin.server import start_in_thread
from worker.storage.models import CacheEntryRow, JobRow
from worker.storage.session import migrate
from worker.storage.settings import Settings


@pytest.fixture(scope="module")
def standin():
    url, stop = start_in_thread(seed=0, error_rate=0.0, fix_rate=1.0, quiet=True)
    yield url
    stop()


@pytest.fixture
def ctx(tmp_path, standin, cells):  # noqa: ANN001
    settings = Settings(data_dir=tmp_path, llm_base_url=standin, llm_model="meco-standin", job_lease_s=30,
                        cache_k={"sort_cubes": 1}, _env_file=None)
    migrate(settings.sql_url)
    context = build_context(settings)
    context.engine.cells = cells
    return context


def _job(ctx, make, body) -> str:  # noqa: ANN001
    with ctx.sessions.begin() as s:
        return make(session=s, tenant="default", **body).id


def _row(ctx, job_id: str) -> JobRow:  # noqa: ANN001
    with ctx.sessions() as s:
        return s.get(JobRow, job_id)


def test_a_task_job_commits_its_plan_and_entry_once(ctx) -> None:
    first = _job(ctx, create_job, {"task": TaskCreate(family="sort_cubes", scene_seed=1)})
    assert run_job(first, ctx) == "succeeded"
    row = _row(ctx, first)
    assert (row.status, row.source, row.attempt, row.admitted) == ("succeeded", "llm", 1, True)
    assert set(row.spec["objects"]) == {"blue_square", "pink_polygon", "yellow_trapezoid"}  # sampled by the worker
    assert run_job(first, ctx) == "skipped"  # finished: nobody takes it again
    again = _job(ctx, create_job, {"task": TaskCreate(family="sort_cubes", scene_seed=1)})
    assert run_job(again, ctx) == "succeeded"
    row2 = _row(ctx, again)
    assert (row2.source, row2.llm_calls, row2.admitted) == ("identical", 0, False)
    with ctx.sessions() as s:
        [entry] = s.query(CacheEntryRow).all()
    assert (entry.job_id, entry.frequency) == (first, 1) and row2.reference_task == entry.id


def test_a_stale_attempt_can_no_longer_write(ctx) -> None:
    job = _job(ctx, create_job, {"task": TaskCreate(family="sort_cubes", scene_seed=2)})
    assert claim(ctx.sessions, job, 30) == 1
    assert claim(ctx.sessions, job, 30) is None  # its lease is live
    with ctx.sessions.begin() as s:
        s.execute(update(JobRow).where(JobRow.id == job).values(lease_until=time.time() - 1))
    assert claim(ctx.sessions, job, 30) == 2  # the first worker is presumed dead
    with ctx.sessions.begin() as s:
        assert s.execute(fenced(job, 1).values(status="succeeded")).rowcount == 0
        assert s.execute(fenced(job, 2).values(error="attempt 2 writes")).rowcount == 1
    assert (_row(ctx, job).status, _row(ctx, job).error) == ("running", "attempt 2 writes")


def test_a_miss_credits_a_similar_global_entry_after_its_commit_never_its_own(ctx) -> None:
    """k = 1: the second solved task sits in the global table below the first; a task similar to it but not
    to the cached one is a cache-table miss, and its global search credits the second."""
    for seed in (1, 3):
        assert run_job(_job(ctx, create_job, {"task": TaskCreate(family="sort_cubes", scene_seed=seed,
                                                                 search_cache=False)}), ctx) == "succeeded"
    with ctx.sessions() as s:
        entries = {e.job_id: e for e in s.query(CacheEntryRow).all()}
    cached = ctx.store.cache_ids("sort_cubes")
    below = next(e for e in entries.values() if e.id not in cached)
    objects = {n: {"position": [p["position"][0] + 0.01, p["position"][1], p["position"][2]], "yaw": p["yaw"]}
               for n, p in below.spec["objects"].items()}
    miss = _job(ctx, create_job, {"task": TaskCreate(family="sort_cubes", objects=objects)})
    assert run_job(miss, ctx) == "succeeded"
    row = _row(ctx, miss)
    assert row.reference_task is None and row.credited_task == below.id
    with ctx.sessions() as s:
        assert s.get(CacheEntryRow, below.id).frequency == 1
        own = s.query(CacheEntryRow).filter(CacheEntryRow.job_id == miss).one_or_none()
    assert own is None or own.id != row.credited_task


def test_validation_and_scenario_jobs_leave_their_result(ctx) -> None:
    task = _job(ctx, create_job, {"task": TaskCreate(family="pack_grocery", scene_seed=0)})
    assert run_job(task, ctx) == "succeeded"
    with ctx.sessions.begin() as s:
        check = create_validation(session=s, body=ValidationCreate(family="pack_grocery", scene_seed=0,
                                                                    task_id=task), caller=Caller("submit")).id
    assert run_job(check, ctx) == "succeeded"
    result = _row(ctx, check).result
    assert (result["valid"], result["success"], result["reasons"]) == (True, True, [])
    made = _job(ctx, create_scenario, {"body": ScenarioCreate(family="pack_grocery", mode="random", seed=4)})
    assert run_job(made, ctx) == "succeeded"
    assert set(_row(ctx, made).result["task"]["objects"]) >= {"apple", "milk"}


def test_the_llm_client_takes_the_three_settings() -> None:
    client = llm_client(Settings(llm_base_url="http://127.0.0.1:9/v1/", llm_model="some-model",
                                 llm_api_key="sk-test", llm_timeout_s=7, _env_file=None))
    assert (client.base_url, client.model, client.timeout_s) == ("http://127.0.0.1:9/v1", "some-model", 7.0)
    assert client._http.headers["Authorization"] == "Bearer sk-test"


def test_an_llm_outage_is_one_log_line_and_its_traceback_at_debug(tmp_path, cells, caplog) -> None:  # noqa: ANN001
    settings = Settings(data_dir=tmp_path, llm_base_url="http://127.0.0.1:9", llm_model="m", llm_timeout_s=1.0,
                        _env_file=None)
    migrate(settings.sql_url)
    context = build_context(settings)
    context.engine.cells = cells
    job = _job(context, create_job, {"task": TaskCreate(family="sort_cubes", scene_seed=1)})
    with caplog.at_level("INFO", logger="worker.jobs.run"):
        assert run_job(job, context) == "failed"
    mine = [r for r in caplog.records if job in r.getMessage()]
    assert len(mine) == 1 and mine[0].levelname == "WARNING" and mine[0].exc_info is None
    assert "LLMError" in mine[0].getMessage() and _row(context, job).error.startswith("LLMError")
    assert _row(context, job).error_code == "LLM_UNAVAILABLE"
