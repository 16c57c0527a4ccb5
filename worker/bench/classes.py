"""`meco bench classes`: how many tasks a family's sampler makes that similarity tells apart. Two tasks of a
low-overlap family can be similar only if Pi holds, that is, if they share their context key (objects,
obstacles, constraints and every object's region: worker/engine/task_model.py), so the distinct keys of the
sampler's draws are its classes. The paper says Make Sandwich "involves nearly 1,000 diverse scenarios"
(section 5.2, on Figure 3); a sampler with far more classes rarely makes a similar task. High-overlap families
are similar by alpha, not by class: their count is the contexts only."""

from __future__ import annotations

from collections.abc import Mapping

from tqdm import tqdm

from sim.families import load
from worker.engine.task_model import context_key


def run_classes_bench(families: list[str], samples: int, paper: Mapping[str, int] | None = None,
                      progress: bool = True) -> dict:
    """Per family: distinct classes among seeds 0..samples-1, and how many had been seen after each eighth of
    them (a count still rising at the end has not saturated); `paper`: the paper's count by family, if any."""
    rows = []
    with tqdm(total=samples * len(families), desc="meco bench classes", disable=not progress, unit="draw") as bar:
        for name in families:
            family, seen, curve = load(name), set(), []
            for seed in range(samples):
                seen.add(context_key(family, family.sample(seed)))
                if (seed + 1) % max(1, samples // 8) == 0 or seed + 1 == samples:
                    curve.append([seed + 1, len(seen)])
                bar.update()
            rows.append({"family": name, "overlap": family.overlap, "samples": samples, "classes": len(seen),
                         "curve": curve, "paper": (paper or {}).get(name)})
    return {"rows": rows}


def format_table(out: dict) -> str:
    lines = [f"{'family':16s} {'overlap':7s} {'draws':>7s} {'classes':>8s} {'paper':>6s}  classes after each "
             "eighth of the draws"]
    for r in out["rows"]:
        paper = f"{r['paper']:6d}" if r["paper"] else f"{'-':>6s}"
        curve = " ".join(str(c) for _, c in r["curve"])
        lines.append(f"{r['family']:16s} {r['overlap']:7s} {r['samples']:7d} {r['classes']:8d} {paper}  {curve}")
    return "\n".join(lines)
