"""`meco bench shift`: the task distribution shifts halfway, with plain LFU and with LFU aging. Phase A repeats
near copies (objects moved by up to 3 mm) of a few scenes of the family's sampler, phase B of a few others, on
the embedded service with a small cache table; the hit rate per window shows how soon phase B's tasks are
served from the cache, as their entries' f overtakes what phase A's gathered (paper: plain LFU; aging halves
every f of the family every `aging` hits). Each setting starts from an empty cache."""

from __future__ import annotations

import sys
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from clients.report import save_png  # noqa: E402
from clients.sdk import MeCoClient  # noqa: E402

JITTER = 0.003  # [m] largest move of an object in a near copy
Service = Callable[[int], AbstractContextManager[MeCoClient]]


def _near(raw: dict[str, Any], rng: np.random.Generator) -> dict[str, Any]:
    objects = {}
    for name, pose in sorted(raw["objects"].items()):
        x, y, z = pose["position"]
        dx, dy = rng.uniform(-JITTER, JITTER, size=2)
        objects[name] = {"position": [x + dx, y + dy, z], "yaw": pose["yaw"]}
    return {**raw, "objects": objects}


def run_shift_bench(service: Service, family: str, agings: list[int], tasks: int, scenes: int = 3,
                    window: int = 4, progress: bool | None = None) -> dict[str, Any]:
    """`tasks` per phase over `scenes` scenes each; `agings` are MECO_LFU_AGING_HITS values (0: plain LFU)."""
    show = sys.stderr.isatty() if progress is None else progress
    runs = []
    with tqdm(total=2 * tasks * len(agings), desc=f"shift {family}", disable=not show, unit="task") as bar:
        for aging in agings:
            rng = np.random.default_rng(0)
            with service(aging) as client:
                bases = [client.scenario(family, "random", seed) for seed in range(2 * scenes)]
                order = ([bases[i] for i in rng.integers(0, scenes, tasks)]
                         + [bases[scenes + i] for i in rng.integers(0, scenes, tasks)])
                sources = []
                for raw in order:
                    task = client.run(_near(raw, rng))
                    sources.append(task.source)
                    bar.update()
            hits = [s in ("identical", "s_planner", "s_planner+llm") for s in sources]
            runs.append({"aging_hits": aging, "sources": sources, "hit": hits,
                         "hit_rate_a": round(float(np.mean(hits[:tasks])), 3),
                         "hit_rate_b": round(float(np.mean(hits[tasks:])), 3),
                         "hit_rate_b_second_half": round(float(np.mean(hits[tasks + tasks // 2:])), 3),
                         "windows": [round(float(np.mean(hits[i:i + window])), 3)
                                     for i in range(0, len(hits), window)]})
    return {"family": family, "tasks_per_phase": tasks, "scenes_per_phase": scenes, "window": window,
            "runs": runs}


def plot(out: dict[str, Any], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.2))
    w = out["window"]
    for run in out["runs"]:
        label = "plain LFU" if run["aging_hits"] == 0 else f"aging every {run['aging_hits']} hits"
        ax.plot([w * (i + 0.5) for i in range(len(run["windows"]))], run["windows"], marker="o", label=label)
    ax.axvline(out["tasks_per_phase"], color="grey", linestyle="--", linewidth=1)
    ax.set_xlabel("task"), ax.set_ylabel(f"hit rate (windows of {w})"), ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"{out['family']}: the distribution shifts at task {out['tasks_per_phase']}")
    ax.legend(loc="lower right")
    return save_png(fig, path)


def format_table(out: dict[str, Any]) -> str:
    lines = [f"{'LFU':22s} {'hit rate A':>10s} {'hit rate B':>10s} {'B, 2nd half':>11s}   windows of {out['window']}"]
    for r in out["runs"]:
        label = "plain" if r["aging_hits"] == 0 else f"aging every {r['aging_hits']} hits"
        lines.append(f"{label:22s} {r['hit_rate_a']:10.2f} {r['hit_rate_b']:10.2f} {r['hit_rate_b_second_half']:11.2f}"
                     f"   {' '.join(f'{v:.2f}' for v in r['windows'])}")
    return "\n".join(lines)
