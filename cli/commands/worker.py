"""`meco worker`: a Celery worker, with the offline stand-in in a thread when no LLM endpoint is configured."""

from __future__ import annotations

import argparse
import os
import sys

from worker.standin.config import MODEL
from worker.standin.server import start_in_thread
from worker.storage.settings import get_settings


def worker(args: argparse.Namespace) -> int:
    settings = get_settings()
    if not settings.redis_url:
        print("meco worker needs MECO_REDIS_URL (the Celery broker); without it meco serve runs local workers",
              file=sys.stderr)
        return 2
    if not settings.llm_base_url:
        url, _ = start_in_thread(seed=settings.standin_seed, quiet=True)
        os.environ.update(MECO_LLM_BASE_URL=url, MECO_LLM_MODEL=MODEL)
        get_settings.cache_clear()
        print(f"meco: no LLM endpoint configured (MECO_LLM_BASE_URL): started the offline stand-in at {url}",
              file=sys.stderr, flush=True)
    # The Celery app reads the settings when it is made: only now, with the stand-in's URL in place.
    from worker.jobs.celery_worker import app

    argv = ["worker", f"--loglevel={args.log_level.upper()}", f"--concurrency={args.concurrency}", "-Q", "meco",
            "--pool=prefork", "--without-gossip", "--without-mingle"]
    if args.name:
        argv += ["-n", args.name]
    app.worker_main(argv)
    return 0
