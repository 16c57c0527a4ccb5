"""The running tallies of finished tasks (SQLite and a real PostgreSQL): every concurrent commit counted, the
migration's backfill equal to counting each job as it commits, and percentiles read from the histogram; the
migrations that move rows (error codes, tenants)."""

from __future__ import annotations

import threading
import time
import uuid

import pytest
from alembic import command
from alembic.config import Config
from sqlalchemy import func, insert, select, text

from devtools.servers import PostgresServer
from sim.plan import Plan
from worker.engine.engine import Metrics, Solution
from worker.storage import tallies
from worker.storage.models import ApiKeyRow, CacheEntryRow, JobRow, LfuClockRow, PlanRow
from worker.storage.session import MIGRATIONS, make_engine, migrate, sessions
from worker.storage.sqlstore import SqlStore


@pytest.fixture(scope="module")
def postgres():
    with PostgresServer() as pg:
        yield pg


@pytest.fixture(params=["sqlite", "postgresql"])
def url(request, tmp_path) -> str:  # noqa: ANN001
    return f"sqlite:///{tmp_path / 'meco.db'}" if request.param == "sqlite" else request.getfixturevalue(
        "postgres").fresh_database_url()


def _job(i: int, family: str = "fam_a") -> dict:
    """A finished task row: every third a miss planned by the LLM (one a near miss), the rest hits."""
    hit = i % 3 != 0
    return {"id": uuid.uuid4().hex, "kind": "task", "family": family, "spec": {}, "planner": "central",
            "memoize": True, "search_cache": True, "admit": True, "status": "succeeded" if i % 5 else "failed",
            "attempt": 1, "source": "s_planner" if hit else "llm", "reference_task": "ref" if hit else None,
            "planning_time_s": 0.2 + 0.01 * i if hit else 3.0 + 0.1 * i, "llm_calls": 0 if hit else 4,
            "prompt_tokens": 0 if hit else 1000 + i, "completion_tokens": 0 if hit else 100,
            "search": {"near_miss": i == 3}, "created_at": time.time(), "finished_at": time.time(), "seed": 0}


def _solution(row: dict) -> tuple[JobRow, Solution]:
    m = Metrics(planning_time_s=row["planning_time_s"], llm_calls=row["llm_calls"],
                prompt_tokens=row["prompt_tokens"], completion_tokens=row["completion_tokens"])
    sol = Solution(row["status"] == "succeeded", row["source"], Plan([]), m, reference_task=row["reference_task"])
    sol.search = row["search"]  # the search record the engine attaches
    return JobRow(tenant="default", family=row["family"], memoize=row["memoize"]), sol


def test_concurrent_commits_are_all_counted(url: str) -> None:
    migrate(url)
    sm = sessions(make_engine(url))
    rows = [_job(i) for i in range(60)]

    def commit(part: list[dict]) -> None:
        for row in part:
            with sm.begin() as s:
                tallies.record_finished(s.connection(), *_solution(row))

    threads = [threading.Thread(target=commit, args=(rows[i::4],)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    with sm() as s:
        t = tallies.read(s.connection())["fam_a"]
        series = tallies.minutes(s.connection(), "fam_a")
    # 40 found a reference; 8 of them failed (every fifth row fails): failed reuses, not hits.
    assert (t.n("hits"), t.n("failed_reuses"), t.n("misses"), t.n("near_misses"), t.n("llm_tasks")) == (32, 8, 20, 1,
                                                                                                        20)
    assert t.n("prompt_tokens") == sum(r["prompt_tokens"] for r in rows)
    assert t.n("succeeded") == sum(r["status"] == "succeeded" for r in rows)
    assert t.cumulative("s_planner")[-1] == ("+Inf", 40) and t.cumulative("llm")[-1] == ("+Inf", 20)
    assert sum(m.hits for m in series) == 32 and sum(m.misses for m in series) == 20


def test_the_migration_tallies_jobs_finished_before_it_as_commits_would(url: str, tmp_path) -> None:  # noqa: ANN001
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    cfg.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    command.upgrade(cfg, "0004")
    engine = make_engine(url)
    rows = [_job(i) for i in range(30)] + [_job(i, "fam_b") for i in range(7)]
    with engine.begin() as conn:
        conn.execute(insert(JobRow.__table__), rows)
    command.upgrade(cfg, "head")
    counted: tuple[dict, dict] = ({}, {})
    for row in rows:
        job, sol = _solution(row)
        part = tallies.increments(tallies.finished_of(job, sol))
        counted[0].update({k: counted[0].get(k, 0.0) + v for k, v in part[0].items()})
    with engine.connect() as conn:
        back = tallies.read(conn)
    for family in ("fam_a", "fam_b"):
        want = {n: v for (f, n, _, _), v in counted[0].items() if f == family and n not in (tallies.HISTOGRAM,
                                                                                           tallies.SUM) and v}
        got = {n: v for n, v in back[family].counters.items() if n != "tasks"}
        assert got == pytest.approx(want), family
        assert back[family].n("tasks") == sum(r["family"] == family for r in rows)


def test_percentiles_come_from_the_buckets() -> None:
    t = tallies.Tallies()
    for seconds in [0.3] * 50 + [0.6] * 45 + [8.0] * 5:
        label = tallies.bucket_of(seconds)
        t.buckets["llm"][label] = t.buckets["llm"].get(label, 0) + 1
    assert 0.25 <= t.quantile("llm", 0.5) <= 0.5  # the 50th of 100 lies in (0.25, 0.5]
    assert 0.5 < t.quantile("llm", 0.95) <= 0.75
    assert 7.5 < t.quantile("llm", 0.99) <= 10.0
    assert tallies.Tallies().quantile("llm", 0.5) is None


def test_the_migration_gives_failed_jobs_the_code_their_message_says(url: str) -> None:
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    cfg.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    command.upgrade(cfg, "0006")
    said = {"gave up after 3 attempts: the worker was lost or timed out": "WORKER_LOST",
            "LLMError: connection refused": "LLM_UNAVAILABLE",
            "the scene is refused: objects interpenetrate (a and b by 1.0 cm)": "INVALID_REQUEST",
            "the task is not complete after the last step": "PLANNING_FAILED",
            "KeyError: 'x'": "INTERNAL_ERROR"}
    rows = [{**_job(5 * i), "error": message} for i, message in enumerate(said)] + [{**_job(1), "error": None}]
    engine = make_engine(url)
    with engine.begin() as conn:
        conn.execute(insert(JobRow.__table__), rows)
    command.upgrade(cfg, "head")
    with engine.connect() as conn:
        got = dict(conn.execute(select(JobRow.error, JobRow.error_code)).all())
    assert got == {**said, None: None}  # the succeeded job has none


def test_the_tenant_migration_moves_every_row_to_the_default_tenant(url: str) -> None:
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    cfg.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    command.upgrade(cfg, "0009")
    engine = make_engine(url)
    rows = [_job(i) for i in range(12)]
    entry = {"id": "e1", "family": "fam_a", "signature": "s", "spec": {"family": "fam_a", "objects": {}},
             "plan_id": "p1", "steps": 1, "frequency": 3, "created_at": 1.0, "fingerprint": "f"}
    with engine.begin() as conn:
        conn.execute(insert(JobRow.__table__), rows)
        conn.execute(insert(PlanRow.__table__), [{"id": "p1", "family": "fam_a", "steps": [], "step_count": 0,
                                                  "created_at": 1.0}])
        conn.execute(insert(CacheEntryRow.__table__), [entry])
        conn.execute(insert(ApiKeyRow.__table__), [{"id": "k1", "prefix": "meco_x", "digest": "d" * 64,
                                                    "role": "admin", "created_at": 1.0}])
        conn.execute(text("INSERT INTO lfu_clocks (family, hits) VALUES ('fam_a', 7)"))  # its key: the family
    command.upgrade(cfg, "head")
    with engine.connect() as conn:
        for table in (JobRow, CacheEntryRow, ApiKeyRow, LfuClockRow):
            assert set(conn.execute(select(table.tenant)).scalars()) == {"default"}, table.__tablename__
        assert conn.execute(select(LfuClockRow.hits)).scalar_one() == 7
        counted = tallies.read_by_tenant(conn)
    assert set(counted) == {("default", "fam_a")} and counted["default", "fam_a"].n("tasks") == 12
    store = SqlStore(sessions(engine), lambda family: 3)
    assert store.exact_ids("fam_a", "") == [] and [t.id for t in store.global_table("fam_a")] == ["e1"]
    assert store.scoped("other").global_table("fam_a") == []
    command.downgrade(cfg, "0009")  # and back: every row kept, the tallies merged by family
    with engine.connect() as conn:
        assert conn.execute(select(func.count()).select_from(CacheEntryRow.__table__)).scalar_one() == 1
        assert conn.execute(text("SELECT SUM(value) FROM stat_counters WHERE name = 'tasks'")).scalar_one() == 12
