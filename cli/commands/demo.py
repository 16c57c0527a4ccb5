"""`meco demo`: what the main job runs."""

from __future__ import annotations

import argparse

from cli.demo import run_demo


def demo(args: argparse.Namespace) -> int:
    return run_demo(args.family.split(",") if args.family else None, args.seed)
