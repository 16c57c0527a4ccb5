"""`meco standin-llm`: the offline LLM stand-in as a server of its own; `meco standin calibrate`: its error
models against the paper."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict

from clients.calibrate import calibrate as run_calibration
from clients.calibrate import format_table
from sim.families import ALL, load
from worker.calibration import measure
from worker.llm.planners import PLANNERS
from worker.standin.config import StandinConfig
from worker.standin.server import serve


def standin_llm(args: argparse.Namespace) -> int:
    serve(args.host, args.port, StandinConfig(seed=args.seed, error_rate=args.error_rate, fix_rate=args.fix_rate,
                                              latency=args.latency, latency_fixed_s=args.latency_fixed_s,
                                              latency_per_token_s=args.latency_per_token_s))
    return 0


def calibrate(args: argparse.Namespace) -> int:
    families = args.families.split(",") if args.families else sorted(ALL)
    if args.planner not in PLANNERS:
        print(f"unknown planner {args.planner!r}; valid: {', '.join(PLANNERS)}", file=sys.stderr)
        return 2
    errors = {name: ", ".join(f"{k.removesuffix('_rate')} {v:g}" for k, v in asdict(load(name).standin.errors).items())
              for name in families}  # also: an unknown family fails here
    rows = run_calibration(measure, args.planner, families, args.seeds, args.workers, progress=sys.stderr.isatty())
    print(json.dumps(rows, indent=2) if args.json else format_table(rows, errors))
    return 0
