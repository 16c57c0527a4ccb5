"""`meco sim`: the MuJoCo twin on its own: expert plans through the checks, scene pictures, a stored plan
validated on a scene, and the twin's hot paths timed."""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from sim.bench import run_bench
from sim.check import check_seeds, parse_seeds, progress, report
from sim.families import load
from sim.render import render as render_twin
from sim.render import save_png
from sim.runner import Cell
from sim.task import TaskSpec
from sim.validate import PlanVerdict, StepReason, validate_plan
from worker.engine.plans import plan_from_public, verdict_public


def check(args: argparse.Namespace) -> int:
    load(args.family)  # an unknown name fails here, listing the known ones
    seeds = parse_seeds(args.seeds)
    results = []
    for r in progress(check_seeds(args.family, seeds, args.workers), len(seeds), args.family):
        results.append(r)
        if not args.json:
            status = "success" if r.success else f"FAILED: {r.reason}"
            print(f"seed {r.seed:3d}  steps {r.steps:2d}  {r.time_s:6.1f} s  {status}", flush=True)
    out = report(args.family, results)
    if args.json:
        print(json.dumps(out))
    else:
        times = [r.time_s for r in results]
        print(f"{args.family}: {sum(r.success for r in results)}/{len(results)} succeeded "
              f"(success_rate {out['success_rate']:.2f}), median {statistics.median(times):.1f} s per task")
    return 0


def render(args: argparse.Namespace) -> int:
    cell = Cell(load(args.family))
    task = cell.family.sample(args.seed)
    if args.after:
        outcome = cell.run_expert(task, args.seed)
        print(f"expert plan: {len(outcome.plan.steps)} steps, success {outcome.success}", file=sys.stderr)
    else:
        cell.reset(task)
    print(save_png(render_twin(cell.twin, args.camera, args.width, args.height), args.out))
    return 0


def validate(args: argparse.Namespace) -> int:
    raw = json.loads(Path(args.plan).read_text())
    family_name = args.family or raw.get("family") or (raw.get("spec") or {}).get("family")
    if family_name is None:
        print("meco sim validate: name the family (--family), or give a task as GET /v1/tasks/{id} returns it",
              file=sys.stderr)
        return 2
    family = load(family_name)
    if args.scene:
        spec = TaskSpec.from_dict(json.loads(Path(args.scene).read_text()))
    elif args.seed is not None:
        spec = family.sample(args.seed)
    elif "spec" in raw:
        spec = TaskSpec.from_dict(raw["spec"])
    else:
        print("meco sim validate: give the scene (--scene FILE or --seed N)", file=sys.stderr)
        return 2
    plan = plan_from_public(family, (raw.get("plan") or raw)["steps"])
    verdict = (PlanVerdict(False, False, [plan]) if isinstance(plan, StepReason)
               else validate_plan(Cell(family), spec, plan))
    if args.json:
        print(json.dumps(verdict_public(verdict)))
    else:
        for r in verdict.reasons:
            who = " ".join(x for x in (r.reason.agent, r.reason.obj) if x)
            print(f"step {r.step} ({r.reason.kind}{', ' + who if who else ''}): {r.reason.message.strip()}")
        print(verdict.summary() if verdict.ok else
              f"invalid: {len(verdict.reasons)} reason(s)" if not verdict.valid else
              "valid, but " + verdict.summary())
    return 0 if verdict.ok else 1


def bench(args: argparse.Namespace) -> int:
    print(json.dumps(run_bench(args.repeat, args.tasks), indent=2) if args.json else run_bench(
        args.repeat, args.tasks, text=True))
    return 0
