"""`meco standin calibrate`: plain planning from fresh MeCoBench scenes against the stand-in, per family, beside
what the paper says that planner achieves (RoCo: Table 1's "w/o S-Planner" row; HMAS-2 and ReAct: section
5.2's Pack Grocery figure; elsewhere the paper gives none). Its table is the README's calibration table."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from tqdm import tqdm

from clients.interval import rate_text, wilson
from clients.paper import PAPER


def target(planner: str, family: str) -> tuple[float | None, str]:
    """The paper's plain success of the planner on the family, and where it says so."""
    if planner == PAPER["table1"]["planner"]:
        value = PAPER["table1"]["rows"]["no-splanner"].get(family)
        return (value[0], "Table 1, w/o S-Planner") if value else (None, "none in the paper")
    value = PAPER["plain_success"]["planners"].get(planner, {}).get(family)
    return (value, "section 5.2") if value is not None else (None, "none in the paper")


def calibrate(measure: Callable[..., dict[str, Any]], planner: str, families: list[str], seeds: int,
              workers: int = 2, progress: bool = True) -> list[dict[str, Any]]:
    """One row per family: the paper's target, plain success over `seeds` fresh scenes, its 95 % interval, and
    whether the target lies inside it. `measure`: the stand-in's plain planning (worker/calibration.py)."""
    rows = []
    with tqdm(total=len(families) * seeds, desc="meco standin calibrate", unit="task", disable=not progress) as bar:
        for family in families:
            bar.set_postfix_str(family)
            out = measure(family, planner, range(seeds), workers, done=lambda _run: bar.update())
            value, source = target(planner, family)
            lo, hi = wilson(out["successes"], out["tasks"])
            rows.append({"family": family, "planner": planner, "target": value, "source": source,
                         "successes": out["successes"], "tasks": out["tasks"], "success_rate": out["success_rate"],
                         "ci95": [round(lo, 3), round(hi, 3)],
                         "target_inside": None if value is None else lo <= value <= hi,
                         "mean_calls": out["mean_calls"], "mean_rounds": out["mean_rounds"]})
    return rows


def format_table(rows: list[dict[str, Any]], errors: dict[str, str]) -> str:
    """The calibration as a Markdown table, each family's error model beside it."""
    lines = ["| family | planner | target (paper) | measured [95 % interval] of n | target inside | error model |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        tgt = "none" if r["target"] is None else f"{r['target']:.2f} ({r['source']})"
        inside = "-" if r["target_inside"] is None else ("yes" if r["target_inside"] else "no")
        lines.append(f"| {r['family']} | {r['planner']} | {tgt} | {rate_text(r['successes'], r['tasks'])} | "
                     f"{inside} | {errors.get(r['family'], '')} |")
    return "\n".join(lines)
