"""The cache store in SQL (SQLite and a real PostgreSQL) and its Redis hot table (a real redis-server): the
global table with exact frequencies, the cache table as its top k, the hot table rebuilt when Redis comes back
empty, and reads falling back to SQL while Redis is down."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from devtools.servers import PostgresServer, RedisServer
from sim.plan import Action, GraspEvent, Plan, Step, Trajectory
from sim.task import ObjectPose, TaskSpec
from worker.engine.task_model import CachedTask
from worker.storage.session import make_engine, migrate, redis_client, sessions
from worker.storage.sqlstore import SqlStore, TooManyPins, count_hits

K = 3


def _task(i: int, family: str = "fam_a", frequency: int = 0) -> CachedTask:
    """A solved task with a one-step plan whose trajectory carries grasp events and exact numbers."""
    spec = TaskSpec(family, {"cube": ObjectPose((0.1 * i, 0.5, 0.2), 0.3)})
    traj = Trajectory(["a/rail", "a/j1"], np.array([0.0, 0.5, 1.25]), np.array([[0.0, 0.1], [0.2, 0.3], [0.4, 0.5]]),
                      [GraspEvent(1, "A", "cube", True)])
    plan = Plan([Step({"A": Action("PICK", "cube", "panel2")}, {"A": [(0.1, 0.2, 0.3)]}, traj)])
    return CachedTask(family, spec, plan, 1, f"sig{i}", frequency=frequency, id=f"t{i:02d}", exact_key=f"x{i}",
                      context_key=f"c{i % 2}")


@pytest.fixture(scope="module")
def postgres():
    with PostgresServer() as pg:
        yield pg


@pytest.fixture(params=["sqlite", "postgresql"])
def store(request, tmp_path) -> SqlStore:  # noqa: ANN001
    url = f"sqlite:///{tmp_path / 'meco.db'}" if request.param == "sqlite" else request.getfixturevalue(
        "postgres").fresh_database_url()
    migrate(url)
    return SqlStore(sessions(make_engine(url)), lambda family: K)


def test_a_task_comes_back_exactly_as_it_went_in(store: SqlStore) -> None:
    task = _task(1, frequency=2)
    store.add(task)
    back = store.get(task.id)
    assert back.spec == task.spec and back.plan.to_dict() == task.plan.to_dict()
    assert (back.family, back.steps, back.signature, back.frequency) == ("fam_a", 1, "sig1", 2)
    assert (back.exact_key, back.context_key) == ("x1", "c1")
    assert store.exact_ids("fam_a", "x1") == [task.id]
    assert store.exact_ids("fam_a", "x2") == [] and store.get("nope") is None


def test_candidates_are_looked_up_by_context_key_and_keyless_rows_get_their_keys(store: SqlStore) -> None:
    for i in range(5):
        store.add(_task(i))
    assert store.context_ids("fam_a", "c1") == ["t01", "t03"]
    assert store.context_ids("fam_a", "c0", among=["t00", "t01", "t04"]) == ["t00", "t04"]
    assert store.context_ids("fam_b", "c0") == [] and set(store.specs(["t02", "t03"])) == {"t02", "t03"}
    old = _task(7)
    old.exact_key = old.context_key = ""  # as a row written before migration 0004
    store.add(old)
    assert [t.id for t in store.keyless("fam_a")] == ["t07"]
    store.set_keys("t07", "x7", "c1")
    assert store.keyless("fam_a") == [] and store.context_ids("fam_a", "c1") == ["t01", "t03", "t07"]


def test_the_nearest_candidates_come_first_and_are_bounded(store: SqlStore) -> None:
    for i in range(6):
        store.add(_task(i))  # context c0: t00, t02, t04 (signatures sig0, sig2, sig4)
    assert store.nearest_ids("fam_a", "c0", "sig4", 10) == ["t04", "t00", "t02"]
    assert store.nearest_ids("fam_a", "c0", "sig4", 2) == ["t04", "t00"]
    assert store.nearest_ids("fam_a", "c0", "none", 2) == ["t00", "t02"]
    assert store.nearest_ids("fam_b", "c0", "sig4", 5) == []


def test_the_cache_table_is_the_top_k_by_frequency_then_recency(store: SqlStore) -> None:
    for i, f in enumerate([0, 5, 1, 5, 2]):
        store.add(_task(i, frequency=f))
    store.add(_task(9, family="fam_b", frequency=9))
    # t01 and t03 tie on f = 5: the later added is the more recent.
    assert store.cache_ids("fam_a") == ["t03", "t01", "t04"]
    assert store.increment("t00") == 1 and store.increment("t00") == 2
    assert store.cache_ids("fam_a")[:2] == ["t03", "t01"] and len(store.cache_ids("fam_a")) == K
    assert store.cache_ids("fam_b") == ["t09"]
    assert store.delete("t03") and not store.delete("t03")
    assert "t03" not in store.cache_ids("fam_a") and len(store.global_table("fam_a")) == 4


def test_concurrent_hits_are_all_counted(store: SqlStore) -> None:
    store.add(_task(1))
    threads = [threading.Thread(target=lambda: [store.increment("t01") for _ in range(25)]) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert store.get("t01").frequency == 100


@pytest.fixture
def hot(tmp_path):  # noqa: ANN001
    with RedisServer() as rd:
        url = f"sqlite:///{tmp_path / 'meco.db'}"
        migrate(url)
        yield SqlStore(sessions(make_engine(url)), lambda family: K, redis_client(rd.url)), rd


def test_the_hot_table_follows_sql_and_is_rebuilt_when_redis_comes_back_empty(hot) -> None:  # noqa: ANN001
    store, rd = hot
    for i, f in enumerate([1, 4, 2, 3]):
        store.add(_task(i, frequency=f))
    assert store.cache_ids("fam_a") == ["t01", "t03", "t02"]
    r = store.hot.r
    assert r.exists(store.hot.ready) and r.zcard(store.hot.rank_key("fam_a")) == 4
    store.increment("t00")
    store.increment("t00")
    store.increment("t00")  # f 4: t00 ties t01 and is the more recently used
    assert store.cache_ids("fam_a")[:2] == ["t00", "t01"]
    assert store.get("t00").frequency == 4
    r.flushall()  # Redis restarted empty
    assert store.cache_ids("fam_a")[:2] == ["t00", "t01"] and r.exists(store.hot.ready)
    assert r.zcard(store.hot.rank_key("fam_a")) == 4


def test_a_redis_outage_sends_reads_to_sql(hot) -> None:  # noqa: ANN001
    store, rd = hot
    for i, f in enumerate([1, 3, 2]):
        store.add(_task(i, frequency=f))
    rd.stop()
    assert store.cache_ids("fam_a") == ["t01", "t02", "t00"]
    assert store.get("t01").frequency == 3
    assert store.increment("t00") == 2  # SQL takes the hit; the hot table catches up when it is rebuilt


def test_lfu_aging_halves_a_familys_frequencies_every_period_of_hits(store: SqlStore) -> None:
    store.add(_task(1, frequency=9))
    store.add(_task(2, frequency=3))
    store.add(_task(3, family="fam_b", frequency=8))
    with store.sessions.begin() as s:
        assert not count_hits(s, "default", "fam_a", 3, period=0)  # the paper's plain LFU: never
        assert not count_hits(s, "default", "fam_a", 3, period=4)
    assert store.get("t01").frequency == 9
    with store.sessions.begin() as s:
        assert count_hits(s, "default", "fam_a", 2, period=4)  # the 4th hit of fam_a
    assert [store.get(i).frequency for i in ("t01", "t02", "t03")] == [4, 1, 8]
    with store.sessions.begin() as s:
        assert not count_hits(s, "default", "fam_a", 2, period=4) and count_hits(s, "default", "fam_a", 1, period=4)
    assert [store.get(i).frequency for i in ("t01", "t02")] == [2, 0]


@pytest.mark.parametrize("with_redis", [False, True])
def test_a_pinned_entry_stays_in_the_cache_table_whatever_its_frequency(store: SqlStore, with_redis: bool,
                                                                        request) -> None:  # noqa: ANN001
    if with_redis:
        store = request.getfixturevalue("hot")[0]
    store.add(_task(0, frequency=0))
    assert store.pin("t00", True).pinned and store.pin("nope", True) is None
    for i in range(1, K + 2):  # k + 1 entries used more often compete for the table
        store.add(_task(i, frequency=10 + i))
    store.increment("t01")
    assert store.cache_ids("fam_a") == ["t00", "t04", "t03"]
    assert store.get("t00").frequency == 0
    store.pin("t01", True)
    store.pin("t02", True)
    with pytest.raises(TooManyPins, match="3 entries of fam_a are pinned already"):
        store.pin("t03", True)
    assert store.pin("t00", False).pinned is False
    ids = store.cache_ids("fam_a")  # the pinned first (their order among them does not matter), then by f
    assert sorted(ids[:2]) == ["t01", "t02"] and ids[2] == "t04"


def test_a_tenant_sees_only_its_own_entries_in_sql_and_in_redis(hot) -> None:  # noqa: ANN001
    """Two tenants on one database and one Redis: the same task cached by each is two entries, and neither's
    reads, frequencies, pins or deletes reach the other's."""
    a, _ = hot
    b = a.scoped("b")
    a.add(_task(1, frequency=5))
    b.add(CachedTask(**{**vars(_task(1)), "id": "b01"}))
    assert a.exact_ids("fam_a", "x1") == ["t01"] and b.exact_ids("fam_a", "x1") == ["b01"]
    assert a.cache_ids("fam_a") == ["t01"] and b.cache_ids("fam_a") == ["b01"]
    assert b.get("t01") is None and b.context_ids("fam_a", "c1", ["t01", "b01"]) == ["b01"]
    assert b.increment("t01") == 0 and a.get("t01").frequency == 5
    assert b.pin("t01", True) is None and not b.delete("t01") and a.get("t01") is not None
    a.hot.r.flushall()  # rebuilt per tenant from SQL
    assert a.cache_ids("fam_a") == ["t01"] and b.cache_ids("fam_a") == ["b01"]
    assert [t.id for t in b.global_table("fam_a")] == ["b01"]


def test_the_cache_tables_signatures_and_scenes_read_without_plans_are_the_decoded_ones(store: SqlStore) -> None:
    """Admission's de-duplication and a miss's explanation read these instead of decoding every plan of the
    table (Make Sandwich's 700: 5 s and 10 s of a task); they must be what the decoded table says."""
    for i in range(5):
        store.add(_task(i, frequency=i % 3))
    store.add(_task(9, family="fam_b"))
    table = store.cache_table("fam_a")
    assert len(table) == K and store.cache_signatures("fam_a") == [t.signature for t in table]
    held = store.specs(store.cache_ids("fam_a"))
    assert held == {t.id: t.spec for t in table}
    assert store.cache_signatures("fam_b") == ["sig9"] and store.cache_signatures("none") == []
