"""`meco bench paper`: the paper's evaluation side by side with ours. Per planner, an embedded service of its own
runs every family x {S1, S2, S3} x {MeCo, plain} and the four ablations (clients/bench.py), and the report puts
the paper's published numbers (clients/data/paper_numbers.json, each with the section it comes from) beside
ours, with the ratio ours / paper."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from contextlib import AbstractContextManager
from pathlib import Path
from typing import Any

import numpy as np

from clients.bench import ALIASES, FILLS, PROTOCOLS, Stores, Warm, kept_run, method_order, run_bench
from clients.carry import arm_finished, forget_lost
from clients.interval import paired_interval, ratio_of_sums, wilson
from clients.report import METHOD_LABEL
from clients.runlog import RunLog
from clients.sdk import MeCoClient
from service.public import PAPER_ABLATIONS

PAPER = json.loads((Path(__file__).parent / "data" / "paper_numbers.json").read_text())
SCENARIOS = ("S1", "S2", "S3")
COLUMNS = ("success_rate", "planning_time_s", "tokens")
# Table 1's rows are the paper's four ablations (sim/names.py PAPER_ABLATIONS), run with Table 1's planner only
# (Figure 3 sets MeCo beside each planner without them); our own variants run under `meco bench --ablations`
# `meco bench paper --scale`: each a preset of --tasks, --planners, --warm and --protocol (a flag given wins). The
# paper's protocol is `full`: 30 tasks a cell, four planners, each family's cache filled to its k, admission on.
SCALES: dict[str, dict[str, Any]] = {
    "custom": {"tasks": 30, "planners": "roco", "warm": "10", "protocol": "deployed", "fill": "planner"},
    "reduced": {"tasks": 10, "planners": "roco,central", "warm": "10", "protocol": "deployed", "fill": "expert"},
    "full": {"tasks": 30, "planners": "roco,central,hmas2,react", "warm": "k", "protocol": "deployed",
             "fill": "expert"},
}


def families_of(planner: str, families: list[str]) -> list[str]:
    """The families a planner runs: all with Table 1's planner; Figure 3's with the others (the paper sets Sweep
    Floor and Arrange Cabinet against RoCo only, Appendix A.1), or all if none of Figure 3's was asked for."""
    if planner == PAPER["table1"]["planner"]:
        return families
    return [f for f in families if f in PAPER["figure3"]["families"]] or families


def run_paper(service: Callable[..., AbstractContextManager[MeCoClient]], families: list[str], tasks: int,
              warm: Warm, planners: list[str], concurrency: int = 2, progress: bool | None = None,
              protocol: str = PROTOCOLS[0], log: RunLog | None = None, report_only: bool = False,
              fill: str = FILLS[0], stores: Callable[[str], Stores] | None = None,
              present: Callable[[str], bool] | None = None) -> dict[str, Any]:
    """One bench per planner on services of its own (`service(name, copy_of=None)`, a name per planner and copy;
    `copy_of`: started from that service's kept store), Table 1's planner with the paper's ablations, the others
    on Figure 3's families; every step kept in `log`. `stores(planner)`: copies of the planner's warm store for
    its arms. With the expert's fill (FILLS) the warm cache does not depend on the planner: the first planner's
    is filled and every later planner's starts from its kept store, with its scenarios (a scenario is a function
    of the store and the seed). `report_only`: no run, the report of what the log holds (a stopped run's
    finished tasks). `present(name)`: whether the service `name`'s store is on this machine (all are, if not
    given); a run carried here with its log only runs again what ran on a lost one (clients/carry.py)."""
    log = log if log is not None else RunLog()
    present = present or (lambda name: True)
    runs = {}
    source = None  # the planner whose expert-filled warm store the later ones start from
    for planner in planners:
        ablations = PAPER_ABLATIONS if planner == PAPER["table1"]["planner"] else ()
        mine, own = log.scope(planner), families_of(planner, families)
        runs[planner] = kept_run(mine, own, list(SCENARIOS), tasks, planner, protocol, ablations, fill)
        finished = runs[planner]["complete"] and all(arm_finished(mine, m, own) for m in _arms(protocol, ablations))
        if report_only or finished:
            source = source or (planner if stores is None or stores(planner).kept_here() else None)
            continue
        copy_of = (f"{source}-warm" if fill == "expert" and source is not None and stores is not None
                   and all(log.scope(source).get("warmed", "", f) is not None for f in own) else None)
        lost = not present(f"{planner}-warm")
        for line in forget_lost(mine, lost, lost and copy_of is None,
                                [m for m in _arms(protocol, ablations) if not present(f"{planner}-{m}")], own):
            print(f"meco bench paper: {planner}: {line} (its store is not on this machine)", file=sys.stderr)
        for family in own if copy_of else ():  # its warm-up and scenarios are the source's: say so, make none
            if mine.get("warmed", "", family) is None:
                mine.put("warmed", "", family, value={**log.scope(source).get("warmed", "", family),
                                                      "copied_from": source})
            for mode, seed in ((ALIASES[s], i) for s in SCENARIOS for i in range(tasks)):
                made = log.scope(source).get("scenario", family, mode, seed)  # made from the same store and seed
                if made is not None and mine.get("scenario", family, mode, seed) is None:
                    mine.put("scenario", family, mode, seed, value=made)
        def arm(name: str, p: str = planner) -> AbstractContextManager[MeCoClient]:
            return service(f"{p}-{name}")

        with service(f"{planner}-warm", copy_of) as client:
            runs[planner] = run_bench(client, own, list(SCENARIOS), tasks, warm, planner, concurrency, progress,
                                      ablations, arm, protocol, mine, fill,
                                      stores(planner) if stores is not None else None)
        source = source or planner
    return {"families": families, "tasks_per_scenario": tasks, "warm_per_family": warm, "planners": planners,
            "protocol": protocol, "runs": runs, "paper": PAPER,
            "complete": all(run["complete"] for run in runs.values())}


def _arms(protocol: str, ablations: tuple[str, ...]) -> tuple[str, ...]:
    """The methods that run on a store of their own (the deployed protocol's arms: all but plain)."""
    return tuple(m for m in method_order(protocol, ablations) if m != "plain") if protocol == "deployed" else ()


def _row(run: dict[str, Any], family: str, scenario: str, method: str) -> dict[str, Any] | None:
    row = next((r for r in run["results"] if (r["family"], r["scenario"], r["method"]) == (family, scenario,
                                                                                        method)), None)
    return row if row is not None and row["tasks"] else None


def _ours(run: dict[str, Any], family: str, scenario: str, method: str) -> list[float] | None:
    row = _row(run, family, scenario, method)
    return None if row is None else [row["success_rate"], row["planning_time_s"]["mean"], row["tokens"]["mean"]]


def _interval(run: dict[str, Any], family: str, scenario: str, method: str, paper: float | None = None) -> str:
    """' [lo, hi] of n, paper inside': our success rate's 95 % interval, its tasks and whether the paper's rate
    lies in it ('' for rows from before intervals)."""
    row = _row(run, family, scenario, method)
    if row is None or "successes" not in row:
        return ""
    lo, hi = wilson(row["successes"], row["tasks"])
    where = "" if paper is None else f", paper {'inside' if lo <= paper <= hi else 'outside'}"
    return f" [{lo:.2f}, {hi:.2f}] of {row['tasks']}{where}"


def _cell(ours: list[float] | None, paper: list[float] | None, interval: str = "") -> str:
    if ours is None:
        return "not run"

    def one(i: int) -> str:
        fmt = "{:.2f}" if i == 0 else "{:.0f}"
        text = fmt.format(ours[i])
        if paper is not None:
            ratio = f" ({ours[i] / paper[i]:.2f}x)" if paper[i] else ""
            text = f"{text} / {fmt.format(paper[i])}{ratio}"
        return text + (interval if i == 0 else "")

    return "<br>".join(one(i) for i in range(3))


def table1(report: dict[str, Any]) -> list[str]:
    """The paper's Table 1 layout (random scenario) for the planner it used, ours / paper (ratio) per cell."""
    spec = report["paper"]["table1"]
    planner = spec["planner"] if spec["planner"] in report["runs"] else report["planners"][0]
    run = report["runs"][planner]
    families = report["families"]
    lines = [f"Table 1 layout ({spec['section']}); ours with the {planner} planner, scenario {spec['scenario']}. "
             "Each cell: success rate, planning time [s], tokens per task, as ours / paper (ours / paper), our "
             "success with its 95 % interval and tasks, and whether the paper's rate lies inside it.", "",
             "| method | " + " | ".join(families) + " |", "| --- |" + " --- |" * len(families)]
    for method in ("no-similarity", "no-splanner", "no-continuous", "no-selective", "meco", "plain"):
        paper = spec["rows"].get(method, {})
        cells = [_cell(_ours(run, f, spec["scenario"], method), paper.get(f),
                       _interval(run, f, spec["scenario"], method, paper[f][0] if f in paper else None))
                 for f in families]
        lines.append(f"| {METHOD_LABEL.get(method, method)} | " + " | ".join(cells) + " |")
    return lines


def reductions(report: dict[str, Any]) -> list[str]:
    """MeCo's planning-time reduction against plain planning per scenario, beside the paper's (section 5.4)."""
    paper = report["paper"]["planning_time_reduction"]
    lines = [f"Planning time saved by MeCo against plain planning ({paper['section']}); ours / paper.", "",
             "| planner | family | S1 random | S2 similar | S3 dissimilar |", "| --- | --- | --- | --- | --- |"]
    for planner, run in report["runs"].items():
        for family in families_of(planner, report["families"]):
            cells = []
            for scenario in ("random", "similar", "dissimilar"):
                meco, plain = _ours(run, family, scenario, "meco"), _ours(run, family, scenario, "plain")
                ours = f"{1 - meco[1] / plain[1]:.2f}" if meco and plain and plain[1] else "-"
                theirs = paper.get(scenario, {}).get(family, paper.get(scenario, {}).get("all"))
                cells.append(ours + (f" / {theirs:.2f}" if theirs is not None else ""))
            lines.append(f"| {planner} | {family} | " + " | ".join(cells) + " |")
    return lines


def _saved(a: np.ndarray, b: np.ndarray) -> float:
    return 1 - ratio_of_sums(a, b)


def _gain(a: np.ndarray, b: np.ndarray) -> float:
    return float(a.mean() - b.mean())


STATS = {"saved": _saved, "gain": _gain}  # a claim's kind -> MeCo's value against plain's on one stratum


def _value(record: dict[str, Any], metric: str) -> float:
    if metric == "tokens":
        return float(record["prompt_tokens"] + record["completion_tokens"])
    return float(record[metric])


def _strata(report: dict[str, Any], scenario: str, metric: str,
            families: list[str]) -> list[tuple[list[float], list[float]]]:
    """Per planner and family, MeCo's and plain's values on the same scenario tasks, paired by task."""
    out = []
    for run in report["runs"].values():
        for family in families:
            mine = [t for t in run.get("tasks", []) if (t["family"], t["scenario"]) == (family, scenario)]
            plain = {t["pair"]: t for t in mine if t["method"] == "plain"}
            pairs = [(_value(t, metric), _value(plain[t["pair"]], metric)) for t in mine
                     if t["method"] == "meco" and t["pair"] in plain]
            if pairs:
                out.append(([a for a, _ in pairs], [b for _, b in pairs]))
    return out


def headline(report: dict[str, Any]) -> list[str]:
    """The paper's headline claims beside ours: each the mean over the planners and Figure 3's families run ("the
    tasks shown") of MeCo against plain on the same tasks, with its 95 % interval (the paired bootstrap,
    resampling tasks within each planner and family) and whether the paper's number lies inside it."""
    spec = report["paper"]["headline"]
    times = report["paper"]["planning_time_reduction"]["random"]
    claims = [*spec["claims"], *({"name": f"planning time saved, S1, {f}", "scenario": "random",
                                  "metric": "planning_time_s", "kind": "saved", "paper": times[f], "families": [f]}
                                 for f in spec["time_families"] if f in report["families"])]
    shown = [f for f in report["families"] if f in report["paper"]["figure3"]["families"]] or report["families"]
    lines = [f"The paper's headline claims ({spec['section']}) beside ours: MeCo against plain planning on the same "
             f"tasks, averaged over our planners and Figure 3's families ({', '.join(shown)}), with the 95 % "
             "interval of the paired bootstrap.", "",
             "| claim | paper | ours [95 %] | strata (planner x family) | paper inside |",
             "| --- | --- | --- | --- | --- |"]
    for c in claims:
        strata = _strata(report, c["scenario"], c["metric"], c.get("families", shown))
        stat = STATS[c["kind"]]
        point = [stat(np.asarray(a), np.asarray(b)) for a, b in strata]
        if not strata or any(math.isnan(v) for v in point):
            lines.append(f"| {c['name']} | {c['paper']:.2f} | - | {len(strata)} | - |")
            continue
        ours, inside = f"{sum(point) / len(point):.2f}", "-"
        ci = paired_interval(strata, stat)
        if ci is not None:
            ours += f" [{ci[0]:.2f}, {ci[1]:.2f}]"
            inside = "yes" if ci[0] <= c["paper"] <= ci[1] else "no"
        lines.append(f"| {c['name']} | {c['paper']:.2f} | {ours} | {len(strata)} | {inside} |")
    return lines


LATENCY_FACTORS = (0.5, 1.0, 2.0)  # the latency model's constants halved, as run, doubled


def sensitivity(report: dict[str, Any]) -> list[str]:
    """MeCo's planning time saved against plain planning per planner and scenario (over the families, ratio of
    sums) with the latency model's two constants scaled by each of LATENCY_FACTORS: scaling both scales a
    task's modelled wait, so each task's time is recomputed from what it modelled, without a rerun."""
    lines = ["Planning time saved by MeCo against plain planning, over the families, with the stand-in's latency "
             "model (per call and per completion token) halved, as run and doubled. A task's time is its "
             "planning time with its modelled LLM wait scaled; nothing is rerun.", "",
             "| planner | scenario | " + " | ".join(f"x{f:g}" for f in LATENCY_FACTORS) + " |",
             "| --- | --- |" + " --- |" * len(LATENCY_FACTORS)]
    for planner, run in report["runs"].items():
        for scenario in ("random", "similar", "dissimilar"):
            mine = [t for t in run.get("tasks", []) if t["scenario"] == scenario]
            plain = {(t["family"], t["pair"]): t for t in mine if t["method"] == "plain"}
            pairs = [(t, plain[t["family"], t["pair"]]) for t in mine
                     if t["method"] == "meco" and (t["family"], t["pair"]) in plain]
            cells = []
            for f in LATENCY_FACTORS:
                a, b = (sum(_scaled(x[i], f) for x in pairs) for i in (0, 1))
                cells.append(f"{1 - a / b:.2f}" if pairs and b else "-")
            lines.append(f"| {planner} | {scenario} | " + " | ".join(cells) + " |")
    return lines


def _scaled(task: dict[str, Any], factor: float) -> float:
    modelled = task.get("modelled_llm_time_s", 0.0)
    return task["planning_time_s"] + (factor - 1) * modelled


def markdown(report: dict[str, Any], header: list[str]) -> str:
    a2 = report["paper"]["appendix_a2"]
    return "\n".join(["# MeCoBench beside the MeCo paper", "", *header, "", "## Headline claims", "",
                      *headline(report), "", "## Ablations", "",
                      *table1(report), "", "## Planning time saved", "", *reductions(report), "",
                      "## Sensitivity to the latency model", "", *sensitivity(report), "",
                      f"The paper's selective-caching ablation ({a2['section']}) gives averages only: success "
                      f"+{a2['success_gain']:.0%}, planning time -{a2['planning_time_reduction']:.0%}, tokens "
                      f"-{a2['token_reduction']:.0%} with selective caching; ours are the 'w/o selective caching' "
                      "rows beside MeCo's.", ""])
