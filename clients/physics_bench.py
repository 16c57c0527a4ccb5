"""`meco bench physics`: what the trajectories' timing costs in physics, the former constant timing (every
segment at 0.5 rad/s) beside the time-optimal one, measured in the same run on the same tasks: the simulated
time of a task's plan, and the physics wall time of a similar task (the S-Planner executing its steps, then
the validator replaying the plan from the initial scene, as the engine does before serving it)."""

from __future__ import annotations

import statistics
import sys
from dataclasses import asdict, dataclass

from tqdm import tqdm

from sim.families import load
from sim.plan import Plan
from sim.runner import Cell
from sim.validate import validate_plan
from worker.engine.scenarios import similar_to_expert
from worker.engine.splanner import run_splanner

TIMINGS = ("constant", "optimal")


@dataclass(frozen=True)
class Sample:
    family: str
    timing: str
    seed: int
    expert_success: bool
    similar_success: bool
    plan_sim_s: float  # simulated duration of the similar task's plan [s]
    physics_wall_s: float  # wall time of its physics: executing its steps, then the validator's replay [s]


def _sample(cell: Cell, seed: int) -> Sample:
    made = similar_to_expert(cell, seed)
    if made is None:
        return Sample(cell.family.name, cell.timing, seed, False, False, 0.0, 0.0)
    ref, similar = made
    cell.reset(similar)
    run = run_splanner(cell, ref, seed)
    verdict = validate_plan(cell, similar, Plan(run.steps))
    wall = run.sim_s + verdict.physics_s
    return Sample(cell.family.name, cell.timing, seed, True, verdict.ok, round(verdict.sim_time_s, 3), round(wall, 4))


def run_physics_bench(families: list[str], tasks: int, progress: bool | None = None) -> dict:
    show = sys.stderr.isatty() if progress is None else progress
    runs = [(f, timing, seed) for f in families for timing in TIMINGS for seed in range(tasks)]
    cells = {(f, timing): Cell(load(f), timing) for f in families for timing in TIMINGS}
    samples = [_sample(cells[f, timing], seed)
               for f, timing, seed in tqdm(runs, desc="meco bench physics", disable=not show, unit="task")]
    rows = []
    for f in families:
        row: dict = {"family": f}
        for timing in TIMINGS:
            mine = [s for s in samples if s.family == f and s.timing == timing]
            timed = [s for s in mine if s.expert_success] or mine  # times of a task the expert solved
            row[timing] = {"expert_success": sum(s.expert_success for s in mine) / len(mine),
                           "similar_success": sum(s.similar_success for s in mine) / len(mine),
                           "plan_sim_s_median": statistics.median(s.plan_sim_s for s in timed),
                           "physics_wall_s_median": statistics.median(s.physics_wall_s for s in timed)}
        for key in ("plan_sim_s_median", "physics_wall_s_median"):
            row[f"{key}_ratio"] = round(row["optimal"][key] / row["constant"][key], 3)
        rows.append(row)
    return {"tasks_per_family": tasks, "rows": rows, "samples": [asdict(s) for s in samples]}


def format_table(out: dict) -> str:
    lines = [f"{'family':14s} {'timing':9s} {'expert':>6s} {'similar':>7s} {'plan sim s':>10s} "
             f"{'physics wall s':>14s}   (medians of {out['tasks_per_family']} similar tasks)"]
    for row in out["rows"]:
        for timing in TIMINGS:
            r = row[timing]
            lines.append(f"{row['family']:14s} {timing:9s} {r['expert_success']:6.2f} {r['similar_success']:7.2f} "
                         f"{r['plan_sim_s_median']:10.2f} {r['physics_wall_s_median']:14.3f}")
        lines.append(f"{row['family']:14s} {'ratio':9s} {'':6s} {'':7s} {row['plan_sim_s_median_ratio']:10.2f} "
                     f"{row['physics_wall_s_median_ratio']:14.2f}")
    return "\n".join(lines)
