"""The deployment shape, for real: PostgreSQL, Redis, `meco serve` and Celery workers (`meco worker`) as separate
processes, all started here. End to end over HTTP; a worker SIGKILLed mid-job; Redis restarted empty; the
service restarted; eight concurrent clients."""

from __future__ import annotations

import json
import random
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest
import redis

from devtools.procs import MECO, Proc, service, wait_http, wait_status, worker
from devtools.servers import PostgresServer, RedisServer

K = {"sort_cubes": 2, "pack_grocery": 2}  # small, so that the bound is exercised
LEASE_S = 4
WAIT_POLL_S = 60  # ?wait's fallback poll: past every wait below, so only the workers' end notices answer in time


class Cluster:
    def __init__(self, pg: PostgresServer, rd: RedisServer, standin_url: str, tmp) -> None:  # noqa: ANN001
        self.pg, self.rd = pg, rd
        self.env = {"MECO_DATABASE_URL": pg.url, "MECO_REDIS_URL": rd.url, "MECO_LLM_BASE_URL": standin_url,
                    "MECO_LLM_MODEL": "meco-standin", "MECO_DATA_DIR": str(tmp), "MECO_JOB_LEASE_S": str(LEASE_S),
                    "MECO_SWEEP_INTERVAL_S": "1", "MECO_BROKER_VISIBILITY_S": "60", "MECO_CACHE_K": json.dumps(K),
                    "MECO_JOB_TIME_LIMIT_S": "300", "MECO_WAIT_POLL_S": str(WAIT_POLL_S)}
        self.service: Proc | None = None
        self.url = ""
        self.workers: dict[str, Proc] = {}
        self.key = ""

    def start_service(self) -> None:
        self.service, self.url = service(self.env)

    def start_worker(self, name: str) -> Proc:
        self.workers[name] = worker(self.env, name)
        return self.workers[name]

    def wait_workers(self, timeout: float = 120) -> None:
        wait_http(f"{self.url}/readyz", self.service, timeout=timeout)

    def http(self) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=120, headers={"Authorization": f"Bearer {self.key}"})

    def stop(self) -> None:
        for w in self.workers.values():
            w.kill()
        if self.service:
            self.service.stop()


@pytest.fixture(scope="module")
def cluster(standin_url, tmp_path_factory):
    with PostgresServer() as pg, RedisServer() as rd:
        c = Cluster(pg, rd, standin_url, tmp_path_factory.mktemp("cluster"))
        try:
            c.start_service()
            made = subprocess.run([MECO, "keys", "create", "--role", "admin"], env={**c.service.env},
                                  capture_output=True, text=True, timeout=120, check=True)
            c.key = made.stdout.strip().splitlines()[-1]
            c.start_worker("w1")
            c.start_worker("w2")
            c.wait_workers()
            yield c
        finally:
            c.stop()


def submit(http: httpx.Client, body: dict) -> dict:
    r = http.post("/v1/tasks", json=body)
    assert r.status_code == 202, r.text
    return wait_status(http, r.json()["id"])


def stats(http: httpx.Client, family: str) -> dict:
    return http.get("/v1/cache/stats").json()["families"][family]


def test_llm_first_then_a_similar_task_without_the_llm(cluster) -> None:
    with cluster.http() as http:
        assert http.get("/readyz").json()["checks"] == {"database": "ok", "redis": "ok", "workers": "ok"}
        first = submit(http, {"family": "sort_cubes", "scene_seed": 11})
        assert (first["status"], first["source"]) == ("succeeded", "llm") and first["metrics"]["llm_calls"] > 0
        assert first["admitted"]
        before = stats(http, "sort_cubes")
        similar = http.post("/v1/scenarios", params={"wait": 60},
                            json={"family": "sort_cubes", "mode": "near", "seed": 11}).json()["task"]
        assert similar["objects"] != first["spec"]["objects"]
        second = submit(http, similar)
        assert second["status"] == "succeeded" and second["source"] == "s_planner"
        assert second["metrics"]["llm_calls"] == 0 and second["metrics"]["prompt_tokens"] == 0
        assert second["reference_task"] is not None
        after = stats(http, "sort_cubes")
        assert after["hits"] == before["hits"] + 1 and after["frequency_sum"] == before["frequency_sum"] + 1


def test_wait_is_answered_by_the_workers_notice_on_redis(cluster) -> None:
    with cluster.http() as http:
        for _ in range(2):  # solved (or identical to the task above), then identical
            t0 = time.monotonic()
            r = http.post("/v1/tasks", params={"wait": 30}, json={"family": "sort_cubes", "scene_seed": 11})
            took = time.monotonic() - t0
            assert r.status_code == 200 and r.json()["status"] == "succeeded", r.text
            assert took < 25, f"answered after {took:.1f} s: at the wait's end, so no notice woke it"
        assert r.json()["source"] == "identical"


def test_a_job_whose_worker_is_killed_finishes_on_another_once(cluster) -> None:
    cluster.workers.pop("w2").kill()
    with cluster.http() as http:
        job = http.post("/v1/tasks", json={"family": "pack_grocery", "scene_seed": 12}).json()["id"]
        wait_status(http, job, ("running",), timeout=60)
        time.sleep(1.0)
        cluster.workers.pop("w1").kill()  # SIGKILL to the worker and its pool child, mid-job
        time.sleep(LEASE_S + 2)
        assert http.get(f"/v1/tasks/{job}").json()["status"] in ("queued", "running")  # not lost, not done
        cluster.start_worker("w3")
        cluster.start_worker("w4")
        task = wait_status(http, job)
        assert task["status"] == "succeeded" and task["attempt"] == 2
        entries = http.get("/v1/cache/entries", params={"family": "pack_grocery", "limit": 500}).json()["data"]
        assert [e["job_id"] for e in entries].count(job) == (1 if task["admitted"] else 0)


def test_redis_restarted_empty_loses_no_job_and_the_hot_table_comes_back(cluster) -> None:
    r = redis.Redis.from_url(cluster.rd.url)
    with cluster.http() as http:
        family_entries = stats(http, "sort_cubes")["global_table"]
        assert family_entries >= 1 and r.exists("meco:hot:default:ready")
        for name in list(cluster.workers):
            cluster.workers.pop(name).kill()
        queued = http.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": 11}).json()["id"]
        cluster.rd.restart(empty=True)  # the queued message and the hot table are gone
        assert not r.exists("meco:hot:default:ready") and not r.keys("meco:hot:default:rank:*")
        cluster.start_worker("w5")
        cluster.start_worker("w6")
        task = wait_status(http, queued)
        assert task["status"] == "succeeded" and task["source"] == "identical" and task["reference_task"]
        assert r.exists("meco:hot:default:ready") and r.zcard("meco:hot:default:rank:sort_cubes") == family_entries
        similar = http.post("/v1/scenarios", params={"wait": 60},
                            json={"family": "sort_cubes", "mode": "near", "seed": 5}).json()["task"]
        hit = submit(http, similar)
        assert hit["reference_task"] is not None and hit["metrics"]["llm_calls"] == 0


def test_the_service_restarted_keeps_every_entry_and_frequency(cluster) -> None:
    def snapshot(http: httpx.Client) -> dict:
        return {e["id"]: e["frequency"] for e in http.get("/v1/cache/entries", params={"limit": 500}).json()["data"]}

    with cluster.http() as http:
        before, stats_before = snapshot(http), http.get("/v1/cache/stats").json()
    assert before
    cluster.service.stop()
    cluster.start_service()
    cluster.wait_workers()
    with cluster.http() as http:
        assert snapshot(http) == before
        assert http.get("/v1/cache/stats").json() == stats_before


def test_the_benchmark_runs_against_the_deployment(cluster, tmp_path) -> None:
    run = subprocess.run([MECO, "bench", "--url", cluster.url, "--key", cluster.key, "--families", "sort_cubes",
                          "--scenarios", "S2", "--tasks", "1", "--warm", "1", "--out", str(tmp_path), "--json"],
                         capture_output=True, text=True, timeout=600, check=False)
    assert run.returncode == 0, run.stderr[-2000:]
    report = json.loads(run.stdout)
    assert report["meta"]["queue"].startswith("celery on redis://127.0.0.1:") and "meco:meco" not in str(report)
    assert report["meta"]["database"].startswith("127.0.0.1:")
    assert report["meta"]["llm_backend"].startswith("offline stand-in (meco-standin) at http://127.0.0.1:")
    assert [(r["scenario"], r["method"], r["tasks"]) for r in report["results"]] == [("similar", "meco", 1),
                                                                                   ("similar", "plain", 1)]
    assert {p.name for p in tmp_path.iterdir()} == {"report.json", "report.md", "figure.png", "success_rate.png",
                                                   "planning_time.png", "tokens.png", "run"}
    assert [p.name for p in (tmp_path / "run").iterdir()] == ["results.jsonl"]  # the run's log, for --resume


def test_eight_concurrent_clients(cluster) -> None:
    specs = [{"family": f, "scene_seed": s} for f in ("sort_cubes", "pack_grocery") for s in (21, 22, 23)]

    def counted(http) -> dict[str, int]:  # noqa: ANN001
        """Per family: the sum of f less the hits that credit one (a read-only run's hits credit none)."""
        stats = http.get("/v1/cache/stats").json()["families"]
        return {f: sum(e["frequency"] for e in http.get("/v1/cache/entries", params={"family": f, "limit": 500})
                       .json()["data"]) - stats[f]["hits"] - stats[f]["global_hits"] for f in K}

    with cluster.http() as http:
        before = counted(http)  # earlier tests ran read-only benchmark tasks on this cluster

    def client(i: int) -> list[dict]:
        rng = random.Random(i)
        with cluster.http() as http:
            ids = [http.post("/v1/tasks", json=rng.choice(specs)).json()["id"] for _ in range(25)]
            return [wait_status(http, t, timeout=900) for t in ids]

    with ThreadPoolExecutor(8) as pool:
        done = [t for batch in pool.map(client, range(8)) for t in batch]
    assert len(done) == 200 and all(t["status"] in ("succeeded", "failed") for t in done)
    sources = {s: sum(t["source"] == s for t in done) for s in sorted({t["source"] for t in done})}
    print(f"200 tasks from 8 clients: sources {sources}, "
          f"{sum(t['status'] == 'succeeded' for t in done)} succeeded")
    with cluster.http() as http:
        all_stats = http.get("/v1/cache/stats").json()["families"]
        for family, k in K.items():
            st = all_stats[family]
            entries = http.get("/v1/cache/entries", params={"family": family, "limit": 500}).json()["data"]
            assert st["entries"] <= k and sum(e["in_cache_table"] for e in entries) == min(k, len(entries))
            assert st["jobs"].get("queued", 0) == 0 and st["jobs"].get("running", 0) == 0
        assert counted(http) == before  # every hit of these (admitting) tasks credited exactly one f
