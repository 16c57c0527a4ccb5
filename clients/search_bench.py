"""`meco bench search`: search time as the global table grows. The global table is filled with solved tasks,
each a distinct scene of the family's sampler planned by its expert (solved once, kept under the data dir,
inserted through the store), into a fresh SQLite database per size, as the embedded default keeps it. A hit is a
task near a cache-table entry (objects moved by a few millimetres, similarity testing says similar), a miss a
sampled scene no cache-table entry is similar to; both are searched as the engine searches (identity by exact
key, candidates by context key, ranking), with the traces of reference paths warm as in a running worker.
The global-table search a miss triggers after its commit is timed beside them."""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from functools import cache
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sim.families import load
from sim.runner import Cell
from sim.task import ObjectPose, TaskSpec
from worker.engine.engine import Engine
from worker.engine.task_model import CachedTask
from worker.llm.client import ChatClient
from worker.storage.session import make_engine, migrate, sessions
from worker.storage.sqlstore import SqlStore

JITTER = 0.003  # [m] largest move of an object in a hit query
QUERIES = 10  # hits and misses per size


@cache
def _cell(family: str) -> Cell:
    return Cell(load(family))


def _solve(family: str, seed: int) -> dict:
    """The expert's plan of the family's scene `seed` as a cached task (or that it failed)."""
    cell = _cell(family)
    spec = cell.family.sample(seed)
    out = cell.run_expert(spec, seed)
    if not out.success:
        return {"seed": seed, "failed": True}
    return {"seed": seed, "task": CachedTask.solved(cell.family, spec, out.plan).to_dict()}


def solved_tasks(family: str, n: int, folder: Path, workers: int, show: bool) -> list[CachedTask]:
    """n expert-solved distinct scenes (seeds 0, 1, ... skipping failures), solved once and kept in `folder`."""
    path = folder / f"search-fill-{family}.jsonl"
    folder.mkdir(parents=True, exist_ok=True)
    done = {}
    if path.exists():
        for line in path.read_text().splitlines():
            row = json.loads(line)
            done[row["seed"]] = row
    tasks = [CachedTask.from_dict(r["task"]) for _, r in sorted(done.items()) if "task" in r]
    fails = sum("failed" in r for r in done.values())
    missing = n - len(tasks)
    if missing > 0:
        seeds = [s for s in range(len(done) + missing + missing // 10 + 2) if s not in done]
        with ProcessPoolExecutor(workers) as pool, path.open("a") as f:
            results = pool.map(_solve, [family] * len(seeds), seeds)
            for row in tqdm(results, total=len(seeds), desc=f"solving {family} scenes", disable=not show):
                f.write(json.dumps(row) + "\n")
                f.flush()
                if "task" in row:
                    tasks.append(CachedTask.from_dict(row["task"]))
                else:
                    fails += 1
    if len(tasks) < n:
        raise SystemExit(f"the expert solved only {len(tasks)} of {n} {family} scenes ({fails} failed)")
    return tasks[:n]


def _near(spec: TaskSpec, rng: np.random.Generator) -> TaskSpec:
    objects = {}
    for o, p in sorted(spec.objects.items()):
        dx, dy = rng.uniform(-JITTER, JITTER, size=2)
        objects[o] = ObjectPose((p.position[0] + dx, p.position[1] + dy, p.position[2]), p.yaw)
    return TaskSpec(spec.family, objects, dict(spec.obstacles), spec.constraints)


def _store(tasks: list[CachedTask], folder: Path, k: int) -> SqlStore:
    url = f"sqlite:///{folder / 'meco.db'}"
    migrate(url)
    store = SqlStore(sessions(make_engine(url)), lambda family: k)
    for t in tasks:
        store.add(CachedTask.from_dict(t.to_dict()))
    return store


def _queries(engine: Engine, store: SqlStore, cell: Cell, rng: np.random.Generator, n: int) -> dict[str, list]:
    """n hit and n miss tasks against the store's cache table (checked by the search itself, which also warms
    the traces of the cache table's reference paths)."""
    family = cell.family.name
    table = store.cache_table(family)
    hits, misses = [], []
    for _ in range(20 * n):
        if len(hits) >= n:
            break
        spec = _near(table[int(rng.integers(len(table)))].spec, rng)
        cell.reset(spec)
        if engine.rank_cache(store, cell, spec).matches:
            hits.append(spec)
    for _ in range(20 * n):
        if len(misses) >= n:
            break
        spec = cell.family.sample(int(rng.integers(1_000_000, 2_000_000)))
        cell.reset(spec)
        if not engine.rank_cache(store, cell, spec).matches:
            misses.append(spec)
    return {"hit": hits, "miss": misses}


def _search_s(engine: Engine, store: SqlStore, cell: Cell, spec: TaskSpec) -> float:
    """The search of one task as the engine does it, without the reset between its two halves."""
    cell.reset(spec)
    t0 = time.perf_counter()
    assert engine.identical(store, cell.family, spec) is None
    engine.rank_cache(store, cell, spec)
    return time.perf_counter() - t0


def run_search_bench(families: list[str], sizes: list[int], queries: int = QUERIES, data_dir: Path = Path("var"),
                     workers: int = 2, progress: bool | None = None) -> dict:
    show = sys.stderr.isatty() if progress is None else progress
    engine = Engine(ChatClient("http://127.0.0.1:9", "unused"))  # the search never calls the LLM
    rows = []
    for family in families:
        tasks = solved_tasks(family, max(sizes), data_dir / "bench", workers, show)
        cell = engine.cell(family)
        k = cell.family.memo.k
        for n in sizes:
            with tempfile.TemporaryDirectory(prefix="meco-search-") as tmp:
                store = _store(tasks[:n], Path(tmp), k)
                made = _queries(engine, store, cell, np.random.default_rng(n), queries)
                times = {kind: [_search_s(engine, store, cell, s) for s in specs] for kind, specs in made.items()}
                credit = []
                for spec in made["miss"]:
                    t0 = time.perf_counter()
                    engine.credit_global(store, spec, set())
                    credit.append(time.perf_counter() - t0)
            rows.append({"family": family, "entries": n, "cache_table": min(n, k),
                         "hit_s": statistics.median(times["hit"]) if times["hit"] else None,
                         "miss_s": statistics.median(times["miss"]) if times["miss"] else None,
                         "global_search_s": statistics.median(credit) if credit else None,
                         "hits": len(times["hit"]), "misses": len(times["miss"])})
    base = {r["family"]: r for r in rows if r["entries"] == min(sizes)}
    for r in rows:
        b = base[r["family"]]
        for key in ("hit_s", "miss_s", "global_search_s"):
            r[f"{key}_ratio"] = round(r[key] / b[key], 2) if r[key] and b[key] else None
    return {"sizes": sizes, "queries": queries, "global_search_bound_s": engine.global_search_s, "rows": rows}


def format_table(out: dict) -> str:
    lines = [f"{'family':14s} {'entries':>7s} {'cache':>5s} {'hit s':>8s} {'ratio':>5s} {'miss s':>8s} {'ratio':>5s} "
             f"{'global s':>8s} {'ratio':>5s}   (medians of {out['queries']} hits and misses; ratios against "
             f"{min(out['sizes'])} entries; the global search is bounded at {out['global_search_bound_s']} s)"]

    def f(v: float | None, w: int, p: int) -> str:
        return f"{v:{w}.{p}f}" if v is not None else f"{'-':>{w}s}"

    for r in out["rows"]:
        lines.append(f"{r['family']:14s} {r['entries']:7d} {r['cache_table']:5d} {f(r['hit_s'], 8, 4)} "
                     f"{f(r['hit_s_ratio'], 5, 2)} {f(r['miss_s'], 8, 4)} {f(r['miss_s_ratio'], 5, 2)} "
                     f"{f(r['global_search_s'], 8, 4)} {f(r['global_search_s_ratio'], 5, 2)}")
    return "\n".join(lines)
