"""`meco standin-llm`: the offline LLM stand-in as a server of its own."""

from __future__ import annotations

import argparse

from worker.standin.config import StandinConfig
from worker.standin.server import serve


def standin_llm(args: argparse.Namespace) -> int:
    serve(args.host, args.port, StandinConfig(seed=args.seed, error_rate=args.error_rate, fix_rate=args.fix_rate,
                                              latency=args.latency, latency_fixed_s=args.latency_fixed_s,
                                              latency_per_token_s=args.latency_per_token_s))
    return 0
