"""`meco bench alpha` (paper, Figure 2): how a subtask's reuse ratio alpha_i predicts whether the S-Planner can
carry it. Each pair is an expert-solved reference scene and a fresh scene of the family's sampler; the S-Planner
is made to reuse the reference whatever its alpha (no similarity test), step by step, in the twin. Every step it
attempted gives each of its subtasks a record: alpha_i (the reference replayed in the fresh scene, as
similarity testing computes it) and whether the step was planned and executed. Success rates by alpha interval,
Pick and Place (or the family's verbs) apart; and per pair, whether the S-Planner alone finished the task, by
the task's alpha (the mean over its subtasks, what MeCo compares with tau)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from tqdm import tqdm

from sim.families import load
from sim.runner import Cell
from worker.bench.search import solved_tasks
from worker.engine.similarity import reuse_ratio, same_context
from worker.engine.splanner import run_splanner
from worker.engine.traces import TraceCache

BINS = 10  # intervals of alpha_i: [0, 0.1), ..., [0.9, 1.0]
FRESH_SEED = 3_000_000  # fresh scenes come from seeds the references (0, 1, ...) never use


def _band(alpha: float) -> int:
    return min(BINS - 1, int(alpha * BINS))


def pair_records(cell: Cell, ref: Any, fresh_seed: int,
                 traces: TraceCache) -> tuple[list[dict[str, Any]], dict[str, Any]] | None:
    """The subtask records of one forced reuse and the task's outcome, or None where the two scenes do not
    share a context."""
    family = cell.family
    cur = family.sample(fresh_seed)
    if same_context(family, ref.spec, cur):
        return None
    cell.reset(cur)
    state = cell.twin.state()
    groups = [(j, t.verb) for j, step in enumerate(ref.plan.steps) for t in family.subtasks(step, state).values()]
    sim = reuse_ratio(cell, ref, cur, traces)
    if len(sim.alphas) != len(groups):
        return None
    run = run_splanner(cell, ref, fresh_seed)
    done = len(run.steps)
    records = [{"step": j, "verb": verb, "alpha": round(a, 4), "ok": j < done}
               for (j, verb), a in zip(groups, sim.alphas, strict=True)
               if j <= done and (j < done or run.failed_at == j)]
    task = {"alpha": round(sim.score, 4), "success": family.success(cell.twin.state()), "steps_done": done,
            "steps": len(ref.plan.steps)}
    return records, task


def run_alpha_bench(family_name: str, pairs: int, references: int, data_dir: Path, workers: int = 2,
                    progress: bool | None = None) -> dict[str, Any]:
    show = sys.stderr.isatty() if progress is None else progress
    family = load(family_name)
    refs = solved_tasks(family_name, references, data_dir / "bench", workers, show)
    cell = Cell(family)
    traces = TraceCache()
    records: list[dict[str, Any]] = []
    tasks: list[dict[str, Any]] = []
    skipped = 0
    for i in tqdm(range(pairs), desc=f"forced reuse, {family_name}", disable=not show):
        got = pair_records(cell, refs[i % len(refs)], FRESH_SEED + i, traces)
        if got is None:
            skipped += 1
            continue
        records += [{**r, "pair": i} for r in got[0]]
        tasks.append({**got[1], "pair": i})
    verbs = sorted({r["verb"] for r in records})
    bands = []
    for b in range(BINS):
        row: dict[str, Any] = {"lo": b / BINS, "hi": (b + 1) / BINS}
        for verb in verbs:
            inside = [r["ok"] for r in records if r["verb"] == verb and _band(r["alpha"]) == b]
            row[verb] = {"n": len(inside), "success": round(sum(inside) / len(inside), 3) if inside else None}
        whole = [t["success"] for t in tasks if _band(t["alpha"]) == b]
        row["task"] = {"n": len(whole), "success": round(sum(whole) / len(whole), 3) if whole else None}
        bands.append(row)
    return {"family": family_name, "pairs": pairs, "references": len(refs), "skipped_pairs": skipped,
            "tau": family.memo.tau, "verbs": verbs, "bands": bands, "records": records, "tasks": tasks}


def format_table(out: dict[str, Any]) -> str:
    verbs = [*out["verbs"], "task"]
    lines = [f"{out['family']}: {out['pairs']} forced reuses of {out['references']} references, "
             f"{out['skipped_pairs']} pairs without a shared context; tau {out['tau']}",
             f"{'alpha_i':12s}" + "".join(f" {v + ' n':>9s} {v + ' ok':>9s}" for v in verbs)]
    for row in out["bands"]:
        cells = ""
        for v in verbs:
            c = row[v]
            cells += f" {c['n']:9d} {c['success']:9.2f}" if c["success"] is not None else f" {c['n']:9d} {'-':>9s}"
        lines.append(f"[{row['lo']:.1f}, {row['hi']:.1f}){cells}")
    return "\n".join(lines)
