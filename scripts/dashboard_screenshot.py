"""Make docs/dashboard.png: the embedded service, a short mixed run of tasks (new ones the LLM plans, similar
ones the S-Planner adapts, repeats served as they are), then the dashboard as headless Chromium draws it.

    PYTHONPATH=. .venv/bin/python scripts/dashboard_screenshot.py [--out docs/dashboard.png] [--rounds 3]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import httpx

from clients.sdk import MeCoClient
from devtools.servers import chromium_screenshot
from service.embedded import serve_embedded
from worker.storage.settings import get_settings


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="docs/dashboard.png")
    ap.add_argument("--rounds", type=int, default=3, help="rounds of new, similar and repeated tasks per family")
    args = ap.parse_args()
    settings = get_settings().model_copy(update={"data_dir": Path(tempfile.mkdtemp(prefix="meco-shot-")),
                                                 "database_url": "", "redis_url": "", "port": 0,
                                                 "bootstrap_admin_key": False})
    with serve_embedded(settings) as svc, MeCoClient(svc.url, svc.submit_key) as meco:
        families = sorted(meco.info()["k"])
        for r in range(args.rounds):
            for family in families:
                new = {"family": family, "scene_seed": 2 + r}
                meco.run(new)
                meco.run(meco.scenario(family, "near", seed=r))
                meco.run(new)
            time.sleep(20)  # the chart's next minute
        with httpx.Client(base_url=svc.url, timeout=60) as c:
            deadline = time.monotonic() + 120
            while "rendering…" in c.get("/dashboard").text and time.monotonic() < deadline:
                time.sleep(1)
        chromium_screenshot(f"{svc.url}/dashboard", args.out, size=(1280, 1900))
    print(args.out)


if __name__ == "__main__":
    main()
