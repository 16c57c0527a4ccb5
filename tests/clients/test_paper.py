"""`meco bench paper`'s report: our rows beside the paper's published numbers, with the ratio ours / paper."""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

from cli.commands.bench import scaled
from clients.paper import PAPER, families_of, headline, markdown, reductions, sensitivity, table1
from clients.report import code
from sim.families import ALL


def _row(family: str, scenario: str, method: str, success: float, time_s: float, tokens: float) -> dict:
    return {"family": family, "scenario": scenario, "method": method, "tasks": 5, "success_rate": success,
            "planning_time_s": {"mean": time_s}, "tokens": {"mean": tokens}}


def _report() -> dict:
    rows = [_row("sort_cubes", s, m, 0.5 if m == "plain" else 0.8, 100.0 if m == "plain" else 30.0,
                 50_000.0 if m == "plain" else 9_000.0)
            for s in ("random", "similar", "dissimilar")
            for m in ("meco", "plain", "no-similarity", "no-splanner", "no-continuous", "no-selective")]
    return {"families": ["sort_cubes"], "planners": ["roco"], "runs": {"roco": {"results": rows}}, "paper": PAPER}


def test_every_table1_row_puts_ours_beside_the_papers_with_the_ratio() -> None:
    lines = table1(_report())
    meco = next(line for line in lines if line.startswith("| MeCo |"))
    paper = PAPER["table1"]["rows"]["meco"]["sort_cubes"]  # 0.95, 132.70 s, 19684 tokens
    assert f"0.80 / {paper[0]:.2f} ({0.8 / paper[0]:.2f}x)" in meco
    assert f"30 / {paper[1]:.0f} ({30 / paper[1]:.2f}x)" in meco
    assert f"9000 / {paper[2]:.0f} ({9000 / paper[2]:.2f}x)" in meco
    plain = next(line for line in lines if line.startswith("| plain |"))
    assert "0.50" in plain and " / " not in plain  # the paper has no plain row in Table 1
    assert any(line.startswith("| MeCo w/o selective caching |") for line in lines)


def test_the_planning_time_saved_is_ours_beside_the_papers() -> None:
    row = next(line for line in reductions(_report()) if line.startswith("| roco | sort_cubes |"))
    assert "0.70 / 0.76" in row and "0.70 / 0.80" in row and "0.70 / -0.06" in row
    assert "Table 1 layout" in markdown(_report(), ["- header"])


def test_table1_gives_our_success_with_its_interval_where_the_row_counts_its_successes() -> None:
    report = _report()
    row = next(r for r in report["runs"]["roco"]["results"] if (r["scenario"], r["method"]) == ("random", "meco"))
    row.update(successes=24, tasks=30)
    meco = next(line for line in table1(report) if line.startswith("| MeCo |"))
    assert "[0.63, 0.90] of 30, paper outside" in meco  # Wilson's interval of 24/30; the paper's 0.95 above it
    row.update(successes=28)
    meco = next(line for line in table1(report) if line.startswith("| MeCo |"))
    assert "of 30, paper inside" in meco


def _task(family: str, scenario: str, method: str, pair: int, success: bool, tokens: int, time_s: float) -> dict:
    return {"family": family, "scenario": scenario, "method": method, "pair": pair, "success": success,
            "prompt_tokens": tokens, "completion_tokens": 0, "planning_time_s": time_s}


def test_the_headline_claims_are_ours_beside_the_papers_with_paired_intervals() -> None:
    tasks = []
    for family in ("sort_cubes", "move_rope"):
        for i in range(10):
            hard = 1 + i % 3  # tasks differ by far more than MeCo differs from plain on each
            tasks += [_task(family, "random", "plain", i, i < 7, 1000 * hard, 100.0 * hard),
                      _task(family, "random", "meco", i, True, 100 * hard, 25.0 * hard)]
    report = {"families": ["sort_cubes", "move_rope"], "planners": ["roco"], "paper": PAPER,
              "runs": {"roco": {"results": [], "tasks": tasks}}}
    rows = {line.split(" | ")[0][2:]: line for line in headline(report)[4:]}  # after the caption and the header
    assert rows["tokens saved, S1"] == "| tokens saved, S1 | 0.73 | 0.90 [0.90, 0.90] | 2 | no |"  # paired: exact
    assert rows["success gain, S1"].startswith("| success gain, S1 | 0.29 | 0.30 [")
    assert rows["planning time saved, S1, sort_cubes"] == (
        "| planning time saved, S1, sort_cubes | 0.76 | 0.75 [0.75, 0.75] | 1 | no |")
    for line in rows.values():  # "paper inside" says what the interval says
        cells = line.strip("| ").split(" | ")
        if cells[2] != "-":
            lo, hi = (float(v) for v in cells[2].split("[")[1].rstrip("]").split(", "))
            assert cells[4] == ("yes" if lo <= float(cells[1]) <= hi else "no"), line
    assert rows["success gain, S1"].endswith("| 2 | yes |")  # plain 7 of 10, MeCo all: 0.29 lies in reach
    assert "make_sandwich" not in "".join(rows)  # a family the run did not have makes no row
    assert rows["tokens saved, S2"].endswith("| - | 0 | - |")  # no S2 tasks: nothing claimed


def test_the_latency_sensitivity_rescales_each_tasks_modelled_wait() -> None:
    """MeCo 10 s of which 4 modelled, plain 100 s of which 80: saved 1 - 10/100 as run; halved 1 - 8/60 (both
    waits halved), doubled 1 - 14/180."""
    tasks = [{"family": "sort_cubes", "scenario": "random", "method": m, "pair": 0, "planning_time_s": t,
              "modelled_llm_time_s": w} for m, t, w in (("meco", 10.0, 4.0), ("plain", 100.0, 80.0))]
    report = {**_report(), "runs": {"roco": {"results": [], "tasks": tasks}}}
    row = next(line for line in sensitivity(report) if line.startswith("| roco | random |"))
    assert row == f"| roco | random | {1 - 8 / 60:.2f} | 0.90 | {1 - 14 / 180:.2f} |"
    assert next(line for line in sensitivity(report) if line.startswith("| roco | similar |")).endswith("- | - | - |")


def test_a_scale_fills_the_flags_not_given_and_the_full_one_is_the_papers_protocol() -> None:
    full = scaled(argparse.Namespace(scale="full", tasks=None, planners=None, warm=None, protocol=None, fill=None))
    assert (full.tasks, full.planners.split(","), full.warm, full.protocol, full.fill) == (
        30, ["roco", "central", "hmas2", "react"], "k", "deployed", "expert")
    mine = scaled(argparse.Namespace(scale="reduced", tasks=4, planners=None, warm="3", protocol="read-only",
                                     fill="planner"))
    assert (mine.tasks, mine.planners, mine.warm, mine.protocol, mine.fill) == (4, "roco,central", "3", "read-only",
                                                                                 "planner")


def test_table1s_planner_runs_every_family_and_the_others_figure_3s() -> None:
    every = sorted(ALL)
    assert families_of(PAPER["table1"]["planner"], every) == every
    shown = families_of("central", every)
    assert set(shown) == set(PAPER["figure3"]["families"]) and len(shown) == 4
    left = [f for f in every if f not in shown]
    assert families_of("central", left) == left  # none of Figure 3's asked for: what was asked


def test_a_part_names_the_commit_it_ran() -> None:
    root = Path(__file__).resolve().parents[2]
    head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                          check=True).stdout.strip()
    assert code().split("+")[0] == head
