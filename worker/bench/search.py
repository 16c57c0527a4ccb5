"""`meco bench search`: search time as the global table grows. The global table is filled with solved tasks,
each a distinct scene of the family's sampler planned by its expert (the first SOLVED of them solved once, kept
under the data dir, inserted through the store), and past those with padding: distinct scenes made of the solved
ones (objects moved by up to 2 mm, sharing their plan rows, bulk-inserted, older and never used, so never in the
cache table), into a fresh SQLite database per size, as the embedded default keeps it. A hit is a task near a
cache-table entry (objects moved by a few millimetres, similarity testing says similar), a miss a sampled scene no
cache-table entry is similar to, and every size searches the same ones; each is searched as the engine searches
(identity by exact key, candidates by context key among the cache table, ranking), with the traces of reference
paths warm as in a running worker. The global-table search a miss triggers after its commit is timed beside
them."""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
import uuid
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from dataclasses import replace
from functools import cache
from pathlib import Path

import numpy as np
from sqlalchemy import insert, select
from tqdm import tqdm

from sim.families import load
from sim.runner import Cell
from sim.task import ObjectPose, TaskSpec
from worker.engine.engine import Engine
from worker.engine.task_model import CachedTask, context_key, exact_key, signature
from worker.llm.client import ChatClient
from worker.storage.models import CacheEntryRow, table_of
from worker.storage.session import make_engine, migrate, sessions
from worker.storage.sqlstore import SqlStore

JITTER = 0.003  # [m] largest move of an object in a hit query
PAD_JITTER = 0.002  # [m] largest move of an object of a padding entry from the solved task it is made of
PAD_BATCH = 5000  # padding rows per INSERT
SOLVED = 200  # distinct scenes the expert solves per family (more sizes are padded): the cache tables are of these
QUERIES = 10  # hits and misses, the same at every size
ROUNDS = 5  # times each size searches each task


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


def _near(spec: TaskSpec, rng: np.random.Generator, jitter: float = JITTER) -> TaskSpec:
    objects = {}
    for o, p in sorted(spec.objects.items()):
        dx, dy = rng.uniform(-jitter, jitter, size=2)
        objects[o] = ObjectPose((p.position[0] + dx, p.position[1] + dy, p.position[2]), p.yaw)
    return replace(spec, objects=objects, seed=None)


def _store(tasks: list[CachedTask], folder: Path, k: int, size: int | None = None) -> SqlStore:
    """A fresh SQLite global table of `tasks`, the first of them added last: the most recent rank first among
    equal frequencies, so the cache table of every size holds the first k tasks and the sizes' tables nest.
    `size` beyond the tasks: the rest is padding (_pad)."""
    url = f"sqlite:///{folder / 'meco.db'}"
    migrate(url)
    store = SqlStore(sessions(make_engine(url)), lambda family: k)
    for t in reversed(tasks):
        store.add(CachedTask.from_dict(t.to_dict()))
    if size is not None and size > len(tasks):
        _pad(url, tasks, size - len(tasks), np.random.default_rng(size))
    return store


def _pad(url: str, tasks: list[CachedTask], n: int, rng: np.random.Generator) -> None:
    """n more entries in the global table, each a distinct scene: a solved task's objects moved by up to PAD_JITTER
    (so its own exact key, and its layout's context key), sharing that task's plan row. Older than every solved
    task and never used, they stay out of the cache table, as most of a fleet's entries do; what they weigh on is
    what a search reads of the global table (the identity and context lookups, the global search after a miss)."""
    family = load(tasks[0].family)
    engine = make_engine(url)
    with engine.begin() as conn:
        plan_of = dict(conn.execute(select(CacheEntryRow.id, CacheEntryRow.plan_id)).all())
        oldest = time.time() - 1e6
        rows = []
        for i in range(n):
            src = tasks[i % len(tasks)]
            spec = _near(src.spec, rng, PAD_JITTER)
            at = oldest - i
            rows.append({"id": uuid.uuid4().hex, "family": family.name, "signature": signature(family, spec),
                         "spec": spec.to_dict(), "plan_id": plan_of[src.id], "steps": src.steps, "frequency": 0,
                         "created_at": at, "last_used_at": None, "job_id": None, "exact_key": exact_key(spec),
                         "context_key": context_key(family, spec), "recency": at})
            if len(rows) == PAD_BATCH or i == n - 1:
                conn.execute(insert(table_of(CacheEntryRow)), rows)
                rows = []
    engine.dispose()


def _queries(engine: Engine, stores: list[SqlStore], cell: Cell, rng: np.random.Generator,
             n: int) -> dict[str, list[TaskSpec]]:
    """n hit and n miss tasks, each a hit (or a miss) against every store: hits near an entry of the smallest
    cache table, which every larger one holds too, so that every size searches the same tasks (checked by the
    search itself, which also warms the traces of the cache tables' reference paths)."""
    table = min((s.cache_table(cell.family.name) for s in stores), key=len)
    hits: list[TaskSpec] = []
    misses: list[TaskSpec] = []
    for _ in range(20 * n):
        if len(hits) >= n:
            break
        spec = _near(table[int(rng.integers(len(table)))].spec, rng)
        cell.reset(spec)
        if all(engine.rank_cache(s, cell, spec).matches for s in stores):
            hits.append(spec)
    for _ in range(20 * n):
        if len(misses) >= n:
            break
        spec = cell.family.sample(int(rng.integers(1_000_000, 2_000_000)))
        cell.reset(spec)
        if not any(engine.rank_cache(s, cell, spec).matches for s in stores):
            misses.append(spec)
    return {"hit": hits, "miss": misses}


def _search_s(engine: Engine, store: SqlStore, cell: Cell, spec: TaskSpec) -> float:
    """The search of one task as the engine does it, without the reset between its two halves."""
    cell.reset(spec)
    t0 = time.perf_counter()
    assert engine.identical(store, cell, spec) is None
    engine.rank_cache(store, cell, spec)
    return time.perf_counter() - t0


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def run_search_bench(families: list[str], sizes: list[int], queries: int = QUERIES, data_dir: Path = Path("var"),
                     workers: int = 2, progress: bool | None = None, solved: int = SOLVED) -> dict:
    """Every size searches the same tasks, in ROUNDS rounds that go through the sizes in turn, so that a
    ratio compares like with like and a burst of load on a shared machine falls on every size alike; a
    task's time is its median over the rounds."""
    show = sys.stderr.isatty() if progress is None else progress
    engine = Engine(ChatClient("http://127.0.0.1:9", "unused"))  # the search never calls the LLM
    rows = []
    fill_s: dict[int, float] = {}
    for family in families:
        tasks = solved_tasks(family, min(max(sizes), solved), data_dir / "bench", workers, show)
        cell = engine.cell(family)
        k = cell.family.memo.k
        with ExitStack() as stack:
            stores = {}
            for n in tqdm(sizes, desc=f"filling {family} tables", disable=not show):
                t0 = time.perf_counter()
                stores[n] = _store(tasks[:n], Path(stack.enter_context(tempfile.TemporaryDirectory(
                    prefix="meco-search-"))), k, n)
                fill_s[n] = time.perf_counter() - t0
            made = _queries(engine, list(stores.values()), cell, np.random.default_rng(0), queries)
            runs: dict[tuple[int, str, int], list[float]] = {}
            for _ in tqdm(range(ROUNDS), desc=f"searching {family}", disable=not show):
                for n, store in stores.items():
                    for kind, specs in made.items():
                        for i, spec in enumerate(specs):
                            runs.setdefault((n, kind, i), []).append(_search_s(engine, store, cell, spec))
            for n, store in stores.items():
                credit = []
                for spec in made["miss"]:
                    t0 = time.perf_counter()
                    engine.credit_global(store, spec, set())
                    credit.append(time.perf_counter() - t0)
                times = {kind: [statistics.median(runs[n, kind, i]) for i in range(len(made[kind]))]
                         for kind in made}
                rows.append({"family": family, "entries": n, "solved": min(n, len(tasks)), "cache_table": min(n, k),
                             "fill_s": round(fill_s[n], 1),
                             "hit_s": _median(times["hit"]), "miss_s": _median(times["miss"]),
                             "global_search_s": _median(credit),
                             "hits": len(times["hit"]), "misses": len(times["miss"])})
    base = {r["family"]: r for r in rows if r["entries"] == min(sizes)}
    for r in rows:
        b = base[r["family"]]
        for key in ("hit_s", "miss_s", "global_search_s"):
            r[f"{key}_ratio"] = round(r[key] / b[key], 2) if r[key] and b[key] else None
    return {"sizes": sizes, "queries": queries, "rounds": ROUNDS, "global_search_bound_s": engine.global_search_s,
            "solved": solved, "pad_jitter_m": PAD_JITTER, "rows": rows}


def format_table(out: dict) -> str:
    lines = [f"{'family':14s} {'entries':>7s} {'solved':>6s} {'fill s':>7s} {'cache':>5s} {'hit s':>8s} {'ratio':>5s} "
             f"{'miss s':>8s} {'ratio':>5s} {'global s':>8s} {'ratio':>5s}   (medians of {out['queries']} hits and "
             f"misses, the same at every size, each its median of {out['rounds']} rounds; ratios against "
             f"{min(out['sizes'])} entries; past the solved scenes the table is padded; the global search is bounded "
             f"at {out['global_search_bound_s']} s)"]

    def f(v: float | None, w: int, p: int) -> str:
        return f"{v:{w}.{p}f}" if v is not None else f"{'-':>{w}s}"

    for r in out["rows"]:
        lines.append(f"{r['family']:14s} {r['entries']:7d} {r.get('solved', r['entries']):6d} "
                     f"{f(r.get('fill_s'), 7, 1)} {r['cache_table']:5d} {f(r['hit_s'], 8, 4)} "
                     f"{f(r['hit_s_ratio'], 5, 2)} {f(r['miss_s'], 8, 4)} {f(r['miss_s_ratio'], 5, 2)} "
                     f"{f(r['global_search_s'], 8, 4)} {f(r['global_search_s_ratio'], 5, 2)}")
    return "\n".join(lines)
