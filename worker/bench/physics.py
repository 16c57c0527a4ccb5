"""`meco bench physics`: what a similar hit costs beside the physics of its plan, and what the trajectories' timing
costs in physics (the former constant timing, every segment at 0.5 rad/s, beside the time-optimal one), measured
in the same run on the same tasks. A hit is a near task served by the engine from one cached expert solution:
its wall time (search, S-Planner, the validator's checks and the one physics run that is its validation) is set
against one physics run of the plan it served (the validator run on it alone) plus its search."""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

from tqdm import tqdm

from sim.families import load
from sim.runner import Cell
from sim.validate import StepReason, validate_plan
from worker.engine.engine import Engine
from worker.engine.plans import as_served
from worker.engine.scenarios import similar_to_expert
from worker.engine.store import InMemoryStore
from worker.llm.client import ChatClient, LLMError

TIMINGS = ("constant", "optimal")


@dataclass(frozen=True)
class Sample:
    family: str
    timing: str
    seed: int
    expert_success: bool
    similar_success: bool  # served by the S-Planner alone, and it succeeded
    plan_sim_s: float  # simulated duration of the similar task's plan [s]
    physics_wall_s: float  # wall time of one physics run of that plan [s]
    hit_wall_s: float = 0.0  # wall time of the engine serving the similar task [s]
    search_s: float = 0.0  # its search [s]


def _sample(engine: Engine, cell: Cell, seed: int) -> Sample:
    made = similar_to_expert(cell, seed)
    if made is None:
        return Sample(cell.family.name, cell.timing, seed, False, False, 0.0, 0.0)
    ref, similar = made
    store = InMemoryStore()
    store.add(ref)
    store.refresh(cell.family.name, cell.family.memo.k)
    engine.cells[cell.family.name] = cell
    t0 = time.perf_counter()
    try:
        sol = engine.solve(store, similar, seed=seed, admit_result=False)
    except LLMError:  # the S-Planner could not carry it and asked the (absent) LLM: no plain hit to time
        return Sample(cell.family.name, cell.timing, seed, True, False, 0.0, 0.0)
    hit_wall = time.perf_counter() - t0
    plan = as_served(cell.family, sol.plan)
    if isinstance(plan, StepReason):  # validating it would fail reading its steps
        raise AttributeError(f"step {plan.step} of the served plan does not read back: {plan.reason.message}")
    verdict = validate_plan(cell, similar, plan)
    return Sample(cell.family.name, cell.timing, seed, True, sol.success and sol.source == "s_planner",
                  round(verdict.sim_time_s, 3), round(verdict.physics_s, 4), round(hit_wall, 4),
                  round(sol.metrics.search_time_s, 4))


def run_physics_bench(families: list[str], tasks: int, interval: Callable[[int, int], tuple[float, float]],
                      progress: bool | None = None) -> dict:
    """Per family and timing, the twin's physics and a similar hit's wall time; `interval(successes, n)` is the
    95 % interval the report gives a success rate (the clients' Wilson interval)."""
    show = sys.stderr.isatty() if progress is None else progress
    engine = Engine(ChatClient("http://127.0.0.1:9", "unused"), llm_budget_s=1.0)  # a hit that needs it fails
    runs = [(f, timing, seed) for f in families for timing in TIMINGS for seed in range(tasks)]
    cells = {(f, timing): Cell(load(f), timing) for f in families for timing in TIMINGS}
    samples = [_sample(engine, cells[f, timing], seed)
               for f, timing, seed in tqdm(runs, desc="meco bench physics", disable=not show, unit="task")]
    rows = []
    for f in families:
        row: dict = {"family": f}
        for timing in TIMINGS:
            mine = [s for s in samples if s.family == f and s.timing == timing]
            timed = [s for s in mine if s.expert_success] or mine  # times of a task the expert solved
            hits = [s for s in mine if s.similar_success]
            row[timing] = {"expert_success": sum(s.expert_success for s in mine) / len(mine),
                           "similar_success": len(hits) / len(mine), "n": len(mine),
                           "expert_success_ci95": interval(sum(s.expert_success for s in mine), len(mine)),
                           "similar_success_ci95": interval(len(hits), len(mine)),
                           "plan_sim_s_median": statistics.median(s.plan_sim_s for s in timed),
                           "physics_wall_s_median": statistics.median(s.physics_wall_s for s in timed),
                           "hit_wall_s_median": statistics.median(s.hit_wall_s for s in hits) if hits else None,
                           "hit_over_physics_median": statistics.median(
                               s.hit_wall_s / (s.physics_wall_s + s.search_s) for s in hits) if hits else None}
        for key in ("plan_sim_s_median", "physics_wall_s_median"):
            row[f"{key}_ratio"] = round(row["optimal"][key] / row["constant"][key], 3)
        rows.append(row)
    return {"tasks_per_family": tasks, "rows": rows, "samples": [asdict(s) for s in samples]}


def _rate(rate: float, ci: tuple[float, float]) -> str:
    return f"{rate:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]"


def format_table(out: dict) -> str:
    def f(v: float | None, w: int, p: int) -> str:
        return f"{v:{w}.{p}f}" if v is not None else f"{'-':>{w}s}"

    lines = [f"{'family':14s} {'timing':9s} {'expert':>18s} {'similar':>18s} {'plan sim s':>10s} "
             f"{'physics wall s':>14s} {'hit wall s':>10s} {'hit / (physics + search)':>24s}   (medians of "
             f"{out['tasks_per_family']} similar tasks; success with its 95 % interval; a hit's ratio is of its "
             "own physics run)"]
    for row in out["rows"]:
        for timing in TIMINGS:
            r = row[timing]
            expert, similar = (_rate(r[key], r[f"{key}_ci95"]) for key in ("expert_success", "similar_success"))
            lines.append(f"{row['family']:14s} {timing:9s} {expert:>18s} {similar:>18s} "
                         f"{r['plan_sim_s_median']:10.2f} {r['physics_wall_s_median']:14.3f} "
                         f"{f(r.get('hit_wall_s_median'), 10, 3)} {f(r.get('hit_over_physics_median'), 24, 2)}")
        lines.append(f"{row['family']:14s} {'ratio':9s} {'':18s} {'':18s} {row['plan_sim_s_median_ratio']:10.2f} "
                     f"{row['physics_wall_s_median_ratio']:14.2f}")
    return "\n".join(lines)
