"""`meco bench` in-process: warm a cache with LLM-solved random tasks, then run the same scenario tasks with
MeCo and with plain LLM planning against the same LLM, and compare (paper, section 4)."""

from __future__ import annotations

import copy
import statistics
import sys
from collections.abc import Callable
from dataclasses import dataclass, field

from tqdm import tqdm

from sim.task import TaskSpec
from worker.engine import Engine, Solution
from worker.scenarios import ALIASES, scenario
from worker.store import InMemoryStore

WARM_SEED = 10_000  # warm-up tasks use other seeds than the scenarios
TSTD_TAU = 5.0  # the paper's truncated std: drop values more than 5 std from the mean


def truncated_std(values: list[float], tau: float = TSTD_TAU) -> float:
    if len(values) < 2:
        return 0.0
    mean, std = statistics.fmean(values), statistics.pstdev(values)
    kept = [v for v in values if std == 0 or abs(v - mean) <= tau * std]
    return statistics.pstdev(kept) if len(kept) > 1 else 0.0


@dataclass
class MethodStats:
    solutions: list[Solution] = field(default_factory=list)

    def summary(self) -> dict:
        sols = self.solutions
        times = [s.metrics.planning_time_s for s in sols]
        tokens = [float(s.metrics.tokens) for s in sols]
        calls = [float(s.metrics.llm_calls) for s in sols]
        sources: dict[str, int] = {}
        for s in sols:
            sources[s.source] = sources.get(s.source, 0) + 1
        mean = statistics.fmean
        return {
            "tasks": len(sols),
            "success_rate": round(sum(s.success for s in sols) / len(sols), 4) if sols else 0.0,
            "planning_time_s": {"mean": round(mean(times), 3), "tstd": round(truncated_std(times), 3)},
            "llm_calls": {"mean": round(mean(calls), 3)},
            "prompt_tokens": {"mean": round(mean(s.metrics.prompt_tokens for s in sols), 1)},
            "completion_tokens": {"mean": round(mean(s.metrics.completion_tokens for s in sols), 1)},
            "tokens": {"mean": round(mean(tokens), 1), "tstd": round(truncated_std(tokens), 1)},
            "sources": {k: round(v / len(sols), 3) for k, v in sorted(sources.items())},
        }


def run_bench(engine_factory: Callable[[], Engine], family: str, mode: str, tasks: int, warm: int,
              planner: str, progress: bool | None = None) -> list[dict]:
    """MeCo and plain on the same `tasks` scenario tasks; a fresh store warmed with `warm` random tasks."""
    mode = ALIASES.get(mode, mode)
    show = sys.stderr.isatty() if progress is None else progress
    engine = engine_factory()
    engine.store = InMemoryStore()
    bar = tqdm(total=warm + 2 * tasks, desc=f"{family} {mode}", disable=not show, leave=False)
    cell = engine.cell(family)
    for i in range(warm):
        engine.solve(cell.family.sample(WARM_SEED + i), memoize=True, planner=planner, seed=WARM_SEED + i,
                     search_cache=False)
        bar.update()
    specs: list[TaskSpec] = [scenario(cell, engine.store, mode, seed) for seed in range(tasks)]
    warm_store = engine.store
    meco, plain = MethodStats(), MethodStats()
    for seed, spec in enumerate(specs):
        # Every scenario task meets the warm cache as the scenario was generated against it, so that a
        # dissimilar task stays dissimilar and a similar one does not lean on an earlier scenario task.
        engine.store = copy.deepcopy(warm_store)
        meco.solutions.append(engine.solve(spec, memoize=True, planner=planner, seed=seed))
        bar.update()
        plain.solutions.append(engine.solve(spec, memoize=False, planner=planner, seed=seed))
        bar.update()
    bar.close()
    out = []
    for method, stats in (("meco", meco), ("plain", plain)):
        out.append({"family": family, "scenario": mode, "method": method, "planner": planner, **stats.summary()})
    m, p = out
    for key in ("success_rate",):
        m[f"{key}_ratio"] = round(m[key] / p[key], 3) if p[key] else None
    for key in ("planning_time_s", "tokens", "llm_calls"):
        m[f"{key}_ratio"] = round(m[key]["mean"] / p[key]["mean"], 3) if p[key]["mean"] else None
    return out


def format_table(backend: str, results: list[dict]) -> str:
    lines = [f"LLM backend: {backend}",
             f"{'family':13} {'scenario':10} {'method':6} {'tasks':>5} {'success':>7} {'time s':>8} {'tstd':>7} "
             f"{'calls':>6} {'tokens':>8} {'tstd':>7}  sources"]
    for r in results:
        lines.append(f"{r['family']:13} {r['scenario']:10} {r['method']:6} {r['tasks']:5d} {r['success_rate']:7.2f} "
                     f"{r['planning_time_s']['mean']:8.2f} {r['planning_time_s']['tstd']:7.2f} "
                     f"{r['llm_calls']['mean']:6.1f} {r['tokens']['mean']:8.0f} {r['tokens']['tstd']:7.0f}  "
                     + ", ".join(f"{k} {v:.0%}" for k, v in r["sources"].items()))
        if r["method"] == "meco":
            lines.append(f"{'':13} {'':10} {'ratio':6} {'':5} {r['success_rate_ratio'] or 0:7.2f} "
                         f"{r['planning_time_s_ratio'] or 0:8.2f} {'':7} {r['llm_calls_ratio'] or 0:6.2f} "
                         f"{r['tokens_ratio'] or 0:8.2f}   (MeCo / plain)")
    return "\n".join(lines)
