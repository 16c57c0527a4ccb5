"""`meco bench sweep`: MeCo's success, planning time and tokens against the cache's task count k (paper,
section 5.2). One cache is warmed with max(k) solved tasks (by the planner under test, or by the family's expert:
`fill`, clients.bench FILLS); the service is then started once per k with
that bound, and the same scenario tasks run against each (MeCo reads the cache and leaves it as it is).
Plain LLM planning on the same tasks is the k = 0 line."""

from __future__ import annotations

import json
import sys
import textwrap
from collections.abc import Callable
from contextlib import AbstractContextManager
from dataclasses import asdict
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from tqdm import tqdm  # noqa: E402

from clients.bench import FILLS, Record, parallel, summary, warm_planner, warm_up  # noqa: E402
from clients.interval import row_rate  # noqa: E402
from clients.report import METRICS, WHISKERS, header, interval, save_png  # noqa: E402
from clients.sdk import MeCoClient  # noqa: E402

Service = Callable[[int], AbstractContextManager[MeCoClient]]


def run_sweep(service: Service, family: str, ks: list[int], tasks: int, scenario: str = "random",
              planner: str = "central", concurrency: int = 2, progress: bool | None = None,
              fill: str = FILLS[0]) -> dict[str, Any]:
    show = sys.stderr.isatty() if progress is None else progress
    ks = sorted(set(ks))
    rows, records = [], []
    with tqdm(total=None, desc=f"sweep {family}", disable=not show, unit="task") as bar:
        with service(ks[-1]) as client:
            held = warm_up(client, family, ks[-1], warm_planner(fill, planner), concurrency, bar)["global_table"]
            specs = [client.scenario(family, scenario, seed) for seed in range(tasks)]
            plain = parallel(lambda s: client.run(s, memoize=False, planner=planner), specs, concurrency, bar)
            plain_records = [Record.of(t, scenario, "plain") for t in plain]
            meta = header(client.info(), client.url)
        for k in ks:
            bar.set_postfix_str(f"k={k}")
            with service(k) as client:
                done = parallel(lambda s: client.run(s, memoize=True, admit=False, planner=planner), specs,
                                 concurrency, bar)
                cached = client.stats().families[family].entries
            recs = [Record.of(t, scenario, "meco") for t in done]
            records += [{"k": k, **asdict(r)} for r in recs]
            rows.append({"k": k, "cache_entries": cached, **summary(recs)})
    return {"family": family, "scenario": scenario, "planner": planner, "fill": fill, "warm_entries": held, "ks": ks,
            "rows": rows, "plain": summary(plain_records), "meta": meta,
            "tasks": records + [{"k": 0, **asdict(r)} for r in plain_records]}


def markdown(sweep: dict[str, Any]) -> str:
    h = sweep["meta"]
    lines = [f"# Performance against the cache's task count k: {sweep['family']}, {sweep['scenario']} tasks", "",
             f"- LLM backend: **{h['llm_backend']}**; {h['queue']}; machine {h['machine']['host']} "
             f"({h['machine']['cpus']} CPUs); date {h['date']}",
             f"- {sweep['rows'][0]['tasks'] if sweep['rows'] else 0} tasks per k, the same for every k; the cache "
             f"warmed to {sweep['warm_entries']} entries, planned by "
             + ("the family's expert" if sweep.get("fill") == "expert" else "the planner under test")
             + f" ({sweep['planner']})", "",
             "| k | cache entries | success [95 % interval] | planning time s (mean / p95) | LLM calls | tokens "
             "| sources |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    p = sweep["plain"]
    lines.append(f"| plain (0) | 0 | {row_rate(p)} | {p['planning_time_s']['mean']:.2f} / "
                 f"{p['planning_time_s']['p95']:.2f} | {p['llm_calls']['mean']:.1f} | {p['tokens']['mean']:,.0f} | |")
    for r in sweep["rows"]:
        src = ", ".join(f"{k} {v:.0%}" for k, v in r["sources"].items())
        lines.append(f"| {r['k']} | {r['cache_entries']} | {row_rate(r)} | {r['planning_time_s']['mean']:.2f}"
                     f" / {r['planning_time_s']['p95']:.2f} | {r['llm_calls']['mean']:.1f} | "
                     f"{r['tokens']['mean']:,.0f} | {src} |")
    return "\n".join(lines) + "\n"


def plot(sweep: dict[str, Any]) -> plt.Figure:
    ks = [r["k"] for r in sweep["rows"]]
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.4))
    for ax, (key, label, get) in zip(axes, METRICS, strict=True):
        ys = [get(r) for r in sweep["rows"]]
        whiskers = [interval(r, key) or (y, y) for r, y in zip(sweep["rows"], ys, strict=True)]
        ax.errorbar(ks, ys, yerr=[[max(0.0, y - lo) for (lo, _), y in zip(whiskers, ys, strict=True)],
                                  [max(0.0, hi - y) for (_, hi), y in zip(whiskers, ys, strict=True)]],
                    fmt="o-", color="#2c7fb8", capsize=2, label="MeCo")
        ax.axhline(get(sweep["plain"]), color="#888888", linestyle="--", label="plain LLM")
        ax.set_xscale("log")
        ax.set_xticks(ks, [str(k) for k in ks])
        ax.minorticks_off()
        ax.set_xlabel("cache task count k")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].set_ylim(0, 1.05)
    axes[0].legend(fontsize=8)
    n = "/".join(str(r.get("tasks", "?")) for r in sweep["rows"])
    fig.suptitle(f"{sweep['family']}: MeCo against the cache task count k ({sweep['scenario']} tasks)", fontsize=10)
    fig.supxlabel(textwrap.fill(f"LLM: {sweep['meta']['llm_backend']}. n per k: {n}; plain: "
                                f"{sweep['plain'].get('tasks', '?')}. Points: means; {WHISKERS}", 160),
                  fontsize=7, color="#555555")
    return fig


def write(out: Path, sweep: dict[str, Any]) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "sweep.json", out / "sweep.md", out / "sweep.png"]
    paths[0].write_text(json.dumps(sweep, indent=2))
    paths[1].write_text(markdown(sweep))
    save_png(plot(sweep), paths[2])
    return paths
