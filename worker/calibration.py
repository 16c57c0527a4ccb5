"""Measuring plain LLM planning against the stand-in (no memoization: the feedback loop from a fresh scene; a
module above both the LLM layer and the stand-in, which import neither each other nor it), to calibrate a
family's error model (Family.standin): `meco standin calibrate` for the table of every family against the
paper, `python -m worker.calibration --family <name> --seeds 30` to fit one."""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import statistics
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

from sim.families import load
from sim.runner import Cell
from worker.engine.engine import sampling_seed
from worker.llm.client import BudgetedChat, ChatClient
from worker.llm.loop import plan_with_llm
from worker.llm.planners import PLANNERS
from worker.standin.config import MODEL
from worker.standin.server import start_in_thread


@dataclass(frozen=True)
class TaskRun:
    seed: int
    success: bool
    rounds: int
    steps: int
    s_base: int
    calls: int
    prompt_tokens: int
    completion_tokens: int


_SETUP: dict[str, Any] = {}


def _init(family: str, planner: str, settings: dict[str, Any]) -> None:
    url, _ = start_in_thread(quiet=True, **settings)
    _SETUP.update(cell=Cell(load(family)), planner=planner, client=ChatClient(url, MODEL))


def _run(seed: int) -> TaskRun:
    cell = _SETUP["cell"]
    spec = cell.family.sample(seed)
    cell.reset(spec)
    client = BudgetedChat(_SETUP["client"], math.inf, sampling_seed(seed, spec))  # the task's draws, as served
    r = plan_with_llm(cell, PLANNERS[_SETUP["planner"]](), client, seed)
    return TaskRun(seed, r.success, r.rounds, len(r.steps), cell.family.s_base(spec), r.usage.calls,
                   r.usage.prompt_tokens, r.usage.completion_tokens)


def measure(family: str, planner: str = "central", seeds: range = range(30), workers: int = 2,
            standin_seeds: tuple[int, ...] = (0,), done: Callable[[TaskRun], None] | None = None,
            **settings: Any) -> dict[str, Any]:
    """Success rate and mean calls and tokens per task over `seeds`, once per stand-in seed; `settings` go to
    the stand-in; `done` hears of each task as it ends (a progress bar). Each task's calls carry its sampling
    seed, as the engine's do, so tasks whose prompts read alike (Sort's symbolic scene text) are independent
    draws."""
    runs: list[TaskRun] = []
    for standin_seed in standin_seeds:
        setup = (family, planner, {**settings, "seed": standin_seed})
        with mp.get_context("spawn").Pool(workers, _init, setup) as pool:
            for run in pool.imap(_run, list(seeds)):
                runs.append(run)
                if done is not None:
                    done(run)
    return {
        "family": family, "planner": planner, "settings": settings, "standin_seeds": list(standin_seeds),
        "tasks": len(runs),
        "success_rate": round(sum(r.success for r in runs) / len(runs), 3),
        "successes": sum(r.success for r in runs),
        "mean_calls": round(statistics.mean(r.calls for r in runs), 1),
        "mean_prompt_tokens": round(statistics.mean(r.prompt_tokens for r in runs)),
        "mean_completion_tokens": round(statistics.mean(r.completion_tokens for r in runs)),
        "mean_rounds": round(statistics.mean(r.rounds for r in runs), 2),
        # successes whose plan is longer than S_base: the ones MeCo's admission rule refuses to cache
        "successes_over_s_base": sum(r.success and r.steps > r.s_base for r in runs),
        "runs": [asdict(r) for r in runs],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--family", required=True)
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--error-rate", type=float)
    parser.add_argument("--fix-rate", type=float)
    parser.add_argument("--poor-rate", type=float, help="with --error-rate or --fix-rate: poor plans kept at this")
    parser.add_argument("--silent-rate", type=float, help="with --error-rate or --fix-rate: silent mistakes at this")
    parser.add_argument("--planner", default="central")
    parser.add_argument("--standin-seeds", type=int, default=1, help="stand-in seeds 0..N-1, each over all seeds")
    args = parser.parse_args()
    out = measure(args.family, args.planner, range(args.seeds), args.workers, tuple(range(args.standin_seeds)),
                  error_rate=args.error_rate, fix_rate=args.fix_rate, poor_rate=args.poor_rate,
                  silent_rate=args.silent_rate)
    out.pop("runs")
    print(json.dumps(out))


if __name__ == "__main__":
    main()
