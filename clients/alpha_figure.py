"""Figure 2 from `meco bench alpha`'s results (worker/bench/alpha.py): S-Planner success by alpha_i interval."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from clients.report import save_png  # noqa: E402


def plot(out: dict[str, Any], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(7, 3.4))
    mids = [(r["lo"] + r["hi"]) / 2 for r in out["bands"]]
    for verb in [*out["verbs"], "task"]:
        pts = [(m, r[verb]["success"]) for m, r in zip(mids, out["bands"], strict=True) if r[verb]["n"] >= 3]
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o",
                    label="whole task, by its alpha" if verb == "task" else f"{verb} subtasks")
    if out["tau"]:
        ax.axvline(out["tau"], color="grey", linestyle="--", linewidth=1, label=f"tau {out['tau']}")
    ax.set_xlabel("alpha_i (intervals of 0.1; points with at least 3 subtasks)")
    ax.set_ylabel("S-Planner success"), ax.set_xlim(0, 1), ax.set_ylim(-0.05, 1.05)
    ax.set_title(f"{out['family']}: forced reuse by alpha_i ({out['pairs']} pairs)")
    ax.legend(loc="lower right")
    return save_png(fig, path)
