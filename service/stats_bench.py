"""`meco bench stats`: the time of GET /v1/cache/stats (and /metrics) with few and with many finished jobs in the
database, in the same run. The jobs table is filled through SQL with rows as the workers write them (hits and
misses of every family, their sources, planning times, LLM calls and tokens, search records), and the tallies
are made from them by the same pass the migration runs over jobs finished before it (worker/storage/tallies.py)."""

from __future__ import annotations

import random
import statistics
import tempfile
import time
import uuid
from pathlib import Path

import httpx
from sqlalchemy import insert

from service.embedded import serve_embedded
from worker.storage import tallies
from worker.storage.models import JobRow, table_of
from worker.storage.session import make_engine, migrate
from worker.storage.settings import Settings

BATCH = 5000
SOURCES = (("identical", 0.01), ("s_planner", 1.2), ("s_planner+llm", 2.5), ("llm", 3.0))  # (source, typical s)


def _rows(n: int, families: list[str], rng: random.Random, t0: float) -> list[dict]:
    """`n` finished tasks spread over an hour: a third planned by the LLM, the rest served from the cache."""
    out = []
    for i in range(n):
        source, typical = SOURCES[rng.randrange(len(SOURCES))]
        llm = "llm" in source
        hit = source != "llm"
        finished = t0 + 3600.0 * i / max(1, n)
        out.append({"id": uuid.uuid4().hex, "kind": "task", "family": families[i % len(families)],
                    "spec": {"family": families[i % len(families)], "scene_seed": i}, "planner": "central",
                    "memoize": True, "search_cache": True, "admit": True,
                    "status": "succeeded" if rng.random() < 0.8 else "failed", "attempt": 1, "source": source,
                    "reference_task": uuid.uuid4().hex if hit else None,
                    "planning_time_s": typical * rng.uniform(0.5, 1.5), "llm_calls": rng.randint(3, 40) if llm else 0,
                    "prompt_tokens": rng.randint(20_000, 90_000) if llm else 0,
                    "completion_tokens": rng.randint(1_000, 9_000) if llm else 0,
                    "search": {"summary": "", "near_miss": rng.random() < 0.2} if not hit else None,
                    "created_at": finished - 3.0, "started_at": finished - 2.9, "finished_at": finished, "seed": 0})
    return out


def fill(url: str, n: int, families: list[str], seed: int = 0) -> None:
    """Migrate `url`, insert `n` finished tasks and tally them."""
    migrate(url)
    engine = make_engine(url)
    rng = random.Random(seed)
    t0 = time.time() - 3600.0
    with engine.begin() as conn:
        for start in range(0, n, BATCH):
            conn.execute(insert(table_of(JobRow)), _rows(min(BATCH, n - start), families, rng, t0))
        tallies.backfill(conn)
    engine.dispose()


def _median_s(client: httpx.Client, path: str, repeat: int) -> float:
    client.get(path).raise_for_status()  # warm
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        client.get(path).raise_for_status()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def run_stats_bench(base: Settings, sizes: list[int], families: list[str], repeat: int) -> dict:
    rows = []
    for n in sizes:
        data = Path(tempfile.mkdtemp(prefix=f"meco-stats-{n}-"))
        settings = base.model_copy(update={"data_dir": data, "database_url": "", "redis_url": "", "port": 0,
                                           "bootstrap_admin_key": False})
        t = time.perf_counter()
        fill(settings.sql_url, n, families)
        fill_s = time.perf_counter() - t
        with serve_embedded(settings) as svc, httpx.Client(base_url=svc.url, timeout=60) as client:
            stats = client.get("/v1/cache/stats").json()["families"]
            rows.append({"jobs": n, "fill_s": round(fill_s, 2),
                         "stats_s": round(_median_s(client, "/v1/cache/stats", repeat), 5),
                         "metrics_s": round(_median_s(client, "/metrics", repeat), 5),
                         "hits": sum(f["hits"] for f in stats.values()),
                         "misses": sum(f["misses"] for f in stats.values())})
    first, last = rows[0], rows[-1]
    return {"rows": rows, "repeat": repeat, "stats_ratio": round(last["stats_s"] / first["stats_s"], 3),
            "metrics_ratio": round(last["metrics_s"] / first["metrics_s"], 3)}


def format_table(out: dict) -> str:
    lines = [f"GET /v1/cache/stats and /metrics, medians of {out['repeat']} calls (embedded service, SQLite)",
             f"{'jobs':>8}{'fill s':>9}{'stats s':>10}{'metrics s':>11}{'hits':>8}{'misses':>8}"]
    for r in out["rows"]:
        lines.append(f"{r['jobs']:>8}{r['fill_s']:>9.2f}{r['stats_s']:>10.4f}{r['metrics_s']:>11.4f}"
                     f"{r['hits']:>8}{r['misses']:>8}")
    lines.append(f"ratio {out['rows'][-1]['jobs']} / {out['rows'][0]['jobs']} jobs: stats {out['stats_ratio']:.2f}, "
                 f"metrics {out['metrics_ratio']:.2f} (target: stats < 2)")
    return "\n".join(lines)
