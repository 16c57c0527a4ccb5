"""A benchmark's files: report.json (everything, with every task's id and metrics), report.md (a table per
family and scenario, both methods and the ratios, with the backend, machine and date on top) and PNG figures
laid out like the paper's main figure: rows success rate, planning time, tokens; a column per family; bars per
scenario, MeCo beside plain."""

from __future__ import annotations

import datetime as dt
import json
import math
import os
import platform
import subprocess
import textwrap
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from clients.bench import WARM_SEED  # noqa: E402
from clients.interval import RESAMPLES, row_rate, wilson  # noqa: E402

METRICS = (("success_rate", "success rate", lambda r: r["success_rate"]),
           ("planning_time", "planning time [s]", lambda r: r["planning_time_s"]["mean"]),
           ("tokens", "tokens per task", lambda r: r["tokens"]["mean"]))
LABEL = {"random": "S1 random", "similar": "S2 similar", "dissimilar": "S3 dissimilar",
         "near": "near (not the paper's S2)"}
COLOURS = {"meco": "#2c7fb8", "plain": "#bdbdbd"}
METHOD_LABEL = {"meco": "MeCo", "plain": "plain", "no-similarity": "MeCo w/o similarity testing",
                "no-splanner": "MeCo w/o S-Planner", "no-continuous": "MeCo w/o continuous planning",
                "no-selective": "MeCo w/o selective caching",
                "no-splanner-example": "ours: w/o S-Planner, the reference as the LLM's example",
                "no-selective-fifo": "ours: w/o selective caching, FIFO at k",
                "no-selective-identical": "MeCo w/o selective caching, a cache of identical tasks (A.2)"}


def machine() -> dict[str, Any]:
    return {"host": platform.node(), "platform": platform.platform(), "python": platform.python_version(),
            "cpus": os.cpu_count(), "processor": platform.processor() or platform.machine()}


def code() -> str:
    """The code a run ran: its checkout's commit (with "+changes" if it had uncommitted ones), else the package's
    version. A run resumed in parts names each part's, so that a reader can tell they planned alike."""
    root = Path(__file__).resolve().parent.parent
    try:
        rev = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, check=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        try:
            return f"meco {version('meco')}"
        except PackageNotFoundError:
            return "unknown"
    return rev + ("+changes" if dirty else "")


def header(info: dict[str, Any], url: str) -> dict[str, Any]:
    return {"date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"), "machine": machine(), "service": url,
            "llm_backend": info["llm_backend"], "database": info["database"], "queue": info["queue"], "k": info["k"],
            "extensions": info.get("extensions", {}), "knobs": info.get("knobs", {})}


def knobs_lines(report: dict[str, Any]) -> list[str]:
    """Per family the report measured: the MeCo parameters and the stand-in's error model it ran with."""
    measured = {r["family"] for r in report["results"]}
    return [f"- {f}: " + ", ".join(f"{n} {v:g}" if v is not None else f"{n} none (Pi)" for n, v in knobs.items())
            for f, knobs in sorted((report["meta"].get("knobs") or {}).items()) if f in measured]


def extensions_line(h: dict[str, Any]) -> str:
    """Which of our mechanisms beyond the paper's MeCo the service ran with."""
    on = {k: v for k, v in (h.get("extensions") or {}).items() if v}
    if not on:
        return "MeCo as the paper has it: none of our extensions (more references after an S-Planner failure, " \
               "LFU aging) on"
    return "our extensions on, beyond the paper's MeCo: " + ", ".join(f"{k} {v:g}" for k, v in sorted(on.items()))


def warm_text(warm: int | dict[str, int]) -> str:
    """The warm cache's size in words: one number for every family, or each family's."""
    if isinstance(warm, int):
        return str(warm)
    lo, hi = min(warm.values()), max(warm.values())
    return (f"{lo}" if lo == hi else f"{lo} to {hi}") + " (" + ", ".join(f"{f} {k}" for f, k in warm.items()) + ")"


def _filler(report: dict[str, Any]) -> str:
    """Who planned the warm-up's tasks, and why that one."""
    if report.get("fill") == "expert":
        return ("planned by the family's expert (planner expert, no LLM: a cache an earlier deployment built; "
                "filling caches at the paper's k with the stand-in's LLM planning costs hours here, Pack's plain "
                "RoCo solving about one scene in six)")
    return ("planned by the planner under test (as a deployment's cache is built by its own planner; the paper "
            "fills its caches with tasks 'planned by LLM-empowered methods')")


def _refused(warm: dict[str, Any]) -> str:
    refused = warm.get("refused") or {}
    return f" ({', '.join(f'{n} refused: {why}' for why, n in refused.items())})" if refused else ""


def _pct(share: dict[str, float]) -> str:
    return ", ".join(f"{k} {v:.0%}" for k, v in share.items())


def _protocol(report: dict[str, Any]) -> str:
    """How the test tasks met the cache (clients/bench.py PROTOCOLS)."""
    if report.get("protocol") != "deployed":
        return ("protocol read-only: MeCo reads the cache but does not add to it, so every scenario meets the same "
                "warm cache")
    def held(c: dict[str, Any]) -> str:
        start = (f"{c['copied']} copied" if "copied" in c else f"{c['imported']} imported" if "imported" in c
                 else "its own warm-up")
        return f"{start}, {c.get('entries_after', '?')} in its cache after"

    copies = "; ".join(f"{m}: " + ", ".join(f"{f} {held(c)}" for f, c in per.items())
                       for m, per in report["copies"].items())
    how = ("the warm service's store copied before any test task ran" if any(
        "copied" in c for per in report["copies"].values() for c in per.values())
        else "exported and imported, every entry re-validated")
    return ("protocol deployed: each method of MeCo ran every task with admission on, one at a time, families and "
            f"scenarios in order, on a copy of the warm cache of its own ({how}); plain planning ran them on the "
            f"warm service ({copies})")


def _split(row: dict[str, Any]) -> str:
    """The means of a row's time split ('-' for a row from before the split was reported)."""
    t = row.get("time_split_s")
    return "-" if t is None else f"{t['llm']:.2f} / {t['twin_planning']:.2f} / {t['physics']:.2f} / {t['sum']:.2f}"


def _ratio(row: dict[str, Any], key: str) -> str:
    """'0.19 [0.05, 0.60]': a ratio against plain with its paired bootstrap interval where the row has one; '-'
    where plain's value is 0."""
    v, ci = row[f"{key}_ratio"], row.get(f"{key}_ratio_ci95")
    if v is None:
        return "-"
    return f"{v:.2f}" + (f" [{ci[0]:.2f}, {ci[1]:.2f}]" if ci else "")


def markdown(report: dict[str, Any]) -> str:
    h = report["meta"]
    m = h["machine"]
    lines = [f"# MeCoBench: MeCo beside plain LLM planning ({report['planner']} planner)", "",
             f"- LLM backend: **{h['llm_backend']}**" + (f" ({h['latency_note']})" if h.get("latency_note") else ""),
             f"- service: {h['service']} (database {h['database']}; {h['queue']}; k {h['k']})"
             + (f"; as tenant {h['tenant']}, whose cache and stats its tasks entered" if h.get("tenant") else ""),
             f"- {extensions_line(h)}",
             "- scenes: MeCoBench's sampler (the paper's appendix), for the warm-up and every scenario; S1 draws it "
             "as it is, S2 and S3 keep the draws similarity testing calls similar or dissimilar to the cache",
             "- the offline stand-in's error models (below, standin_*): calibrated with plain RoCo from fresh scenes "
             "against Table 1's w/o S-Planner row (meco standin calibrate; unused with a real LLM)",
             *knobs_lines(report),
             f"- machine: {m['host']}, {m['platform']}, {m['cpus']} CPUs, Python {m['python']}",
             f"- date: {h['date']}",
             f"- {report['tasks_per_scenario']} tasks per scenario, each with every method "
             f"({', '.join(METHOD_LABEL.get(x, x) for x in report.get('methods', ('meco', 'plain')))}); "
             "the cache warmed with "
             f"up to {warm_text(report['warm_per_family'])} random tasks per family, {_filler(report)}, from seeds "
             f"{WARM_SEED} on, disjoint from the scenario seeds 0 to {report['tasks_per_scenario'] - 1}; "
             f"{_protocol(report)}",
             f"- ratios: a method's mean over plain's on the same tasks, with a 95 % interval by the paired "
             f"percentile bootstrap ({RESAMPLES} resamples of the tasks, seed 0)",
             "- warm-up: " + "; ".join(f"{f} {w['global_table']} entries from {w['tried']} tasks tried"
                                       + (f" (the {w['copied_from']} run's, copied)" if "copied_from" in w else "")
                                       + _refused(w) for f, w in report["warm"].items()), ""]
    rows = report["results"]
    for family in dict.fromkeys(r["family"] for r in rows):
        for scenario in dict.fromkeys(r["scenario"] for r in rows if r["family"] == family):
            mine = [r for r in rows if (r["family"], r["scenario"]) == (family, scenario)]
            warmed = report["warm"].get(family)  # none yet in a partial run's planner that has not started
            note = (" (the cache is empty, so these are random tasks)" if scenario == "similar"
                    and warmed is not None and not warmed["global_table"] else "")
            lines += [f"## {family}, {LABEL.get(scenario, scenario)}{note}", "",
                      "| method | tasks | success [95 % interval] | planning time s (mean / tstd / p50 / p95) "
                      "| LLM calls | tokens (mean / tstd) | sources | time s: LLM / twin planning / physics / sum |",
                      "| --- | --- | --- | --- | --- | --- | --- | --- |"]
            for r in mine:
                name, t = METHOD_LABEL.get(r["method"], r["method"]), r["planning_time_s"]
                lines.append(f"| {name} | {r['tasks']} | {row_rate(r)} | {t['mean']:.2f} / {t['tstd']:.2f} "
                             f"/ {t['p50']:.2f} / {t['p95']:.2f} | {r['llm_calls']['mean']:.1f} | "
                             f"{r['tokens']['mean']:,.0f} / {r['tokens']['tstd']:,.0f} | {_pct(r['sources'])} | "
                             f"{_split(r)} |")

            lines += [f"| {METHOD_LABEL.get(r['method'], r['method'])} / plain | | {_ratio(r, 'success_rate')} | "
                      f"{_ratio(r, 'planning_time_s')} | {_ratio(r, 'llm_calls')} | "
                      f"{_ratio(r, 'tokens')} | | |" for r in mine if r["method"] != "plain"] + [""]
    for key, why in report.get("scenarios_not_made", {}).items():
        lines += [f"- {key}: {len(why)} tasks not made ({why[0]})"]
    for family, where in report.get("same_draws", {}).items():
        lines += [f"- {family}: {len(where)} scene(s) drawn more than once (scenario and seed): {'; '.join(where)}"]
    if not report.get("same_draws"):
        lines += ["- no two scenario tasks of a family are the same scene"]
    if report.get("alpha_bands"):
        lines += ["", "## MeCo by the reference's alpha when the task was made", "",
                  "| family | scenario | alpha | tasks | success [95 % interval] | S-Planner alone | LLM calls |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        lines += [f"| {b['family']} | {b['scenario']} | {b['alpha']} | {b['tasks']} | {row_rate(b)} | "
                  f"{b['s_planner_alone']:.2f} | {b['llm_calls']:.1f} |" for b in report["alpha_bands"]]
    return "\n".join(lines)


def interval(row: dict[str, Any], key: str) -> tuple[float, float] | None:
    """A figure's whisker for one bar: Wilson's 95 % interval of a success rate, mean +- 1.96 tstd / sqrt(n)
    for a mean (a normal approximation); None where the row does not say enough."""
    n = row.get("tasks", 0)
    if key == "success_rate":
        return wilson(row["successes"], n) if "successes" in row and n else None
    part = row["planning_time_s" if key == "planning_time" else key]
    if not n or "tstd" not in part:
        return None
    half = 1.96 * part["tstd"] / math.sqrt(n)
    return max(0.0, part["mean"] - half), part["mean"] + half


WHISKERS = "whiskers: 95 % intervals (Wilson's for success, mean +- 1.96 tstd / sqrt(n) otherwise)"


def figure(results: list[dict[str, Any]], metrics: tuple = METRICS, title: str = "",
           caption: str = "") -> plt.Figure:
    """MeCo beside plain per family (columns), metric (rows) and scenario, each bar with its interval and each
    scenario with its task counts; a short `title`, and the backend and the whiskers in the `caption`."""
    families = list(dict.fromkeys(r["family"] for r in results))
    scenarios = list(dict.fromkeys(r["scenario"] for r in results))
    fig, axes = plt.subplots(len(metrics), len(families), figsize=(4.2 * len(families), 3.0 * len(metrics)),
                             squeeze=False)
    width = 0.38
    for col, family in enumerate(families):
        for row, (key, label, value) in enumerate(metrics):
            ax = axes[row][col]
            counts: dict[str, list[str]] = {}  # per scenario, each method's task count
            for i, method in enumerate(("meco", "plain")):
                rows = [next(r for r in results if (r["family"], r["scenario"], r["method"]) == (family, s, method))
                        for s in scenarios]
                ys = [value(r) for r in rows]
                xs = [j + (i - 0.5) * width for j in range(len(scenarios))]
                whiskers = [interval(r, key) or (y, y) for r, y in zip(rows, ys, strict=True)]
                ax.bar(xs, ys, width, color=COLOURS[method], label="MeCo" if method == "meco" else "plain LLM",
                       yerr=[[max(0.0, y - lo) for (lo, _), y in zip(whiskers, ys, strict=True)],
                             [max(0.0, hi - y) for (_, hi), y in zip(whiskers, ys, strict=True)]],
                       capsize=2, error_kw={"elinewidth": 0.8})
                for s, r in zip(scenarios, rows, strict=True):
                    counts.setdefault(s, []).append(str(r.get("tasks", "?")))
            ax.set_xticks(range(len(scenarios)), [f"{LABEL.get(s, s).split()[0]}\nn {'/'.join(counts[s])}"
                                                  for s in scenarios], fontsize=8)
            if row == 0:
                ax.set_title(family)
            if key == "success_rate":
                ax.set_ylim(0, 1.05)
            if col == 0:
                ax.set_ylabel(label)
            ax.grid(axis="y", alpha=0.3)
    axes[0][0].legend(loc="upper right", fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    if caption:
        fig.supxlabel(textwrap.fill(caption, 40 * len(families) + 20), fontsize=7, color="#555555")
    return fig


def save_png(fig: plt.Figure, path: Path) -> Path:
    """Every benchmark picture is written the same way, and its figure closed (the bench draws many)."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write(out: Path, report: dict[str, Any]) -> list[Path]:
    """All the files of one benchmark run; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "report.json", out / "report.md"]
    paths[0].write_text(json.dumps(report, indent=2))
    paths[1].write_text(markdown(report))
    title = f"MeCoBench: MeCo beside plain, {report['planner']} planner"
    caption = f"LLM: {report['meta']['llm_backend']}. n: tasks of MeCo / plain. Bars: means; {WHISKERS}"
    for name, metrics in (("figure", METRICS), *((key, (m,)) for m in METRICS for key in [m[0]])):
        paths.append(save_png(figure(report["results"], metrics, title, caption), out / f"{name}.png"))
    return paths
