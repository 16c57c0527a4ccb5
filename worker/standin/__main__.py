"""`python -m worker.standin`: the stand-in as its own process, as the embedded service starts it (so the
service process never loads the families it reads prompts of)."""

from __future__ import annotations

import argparse

from worker.process import exit_with_parent
from worker.standin.config import LATENCY_MODES, StandinConfig
from worker.standin.server import serve


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m worker.standin")
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, required=True)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--error-rate", type=float, default=None)
    parser.add_argument("--fix-rate", type=float, default=None)
    parser.add_argument("--latency", choices=LATENCY_MODES, default="off")
    parser.add_argument("--parent", type=int, default=None, help="exit when this process is gone")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args()
    if args.parent:
        exit_with_parent(args.parent)
    serve(args.host, args.port, StandinConfig(seed=args.seed, error_rate=args.error_rate, fix_rate=args.fix_rate,
                                              latency=args.latency),
          quiet=args.quiet)


if __name__ == "__main__":
    main()
