"""`meco standin calibrate`: plain planning from fresh scenes beside the paper's number for that planner."""

from __future__ import annotations

import subprocess
import sys

from clients.calibrate import calibrate, format_table, target
from worker.calibration import measure


def test_targets_are_the_papers_numbers_for_the_planner_and_none_where_it_gives_none() -> None:
    assert target("roco", "sort_cubes") == (0.51, "Table 1, w/o S-Planner")
    assert target("roco", "arrange_cabinet") == (0.66, "Table 1, w/o S-Planner")
    assert target("react", "pack_grocery") == target("hmas2", "pack_grocery") == (0.15, "section 5.2")
    assert target("central", "pack_grocery") == (None, "none in the paper")
    assert target("react", "sort_cubes")[0] is None


def test_a_calibration_row_is_measured_with_its_interval_beside_its_target() -> None:
    rows = calibrate(measure, "roco", ["sort_cubes"], 1, workers=1, progress=False)
    (row,) = rows
    assert row["tasks"] == 1 and 0 <= row["successes"] <= 1 and row["target"] == 0.51
    lo, hi = row["ci95"]
    assert lo <= row["success_rate"] <= hi and row["target_inside"] == (lo <= 0.51 <= hi)
    table = format_table(rows, {"sort_cubes": "ErrorModel(...)"})
    assert "| sort_cubes | roco | 0.51 (Table 1, w/o S-Planner) |" in table and "of 1 |" in table


def test_an_unknown_planner_is_refused_by_name() -> None:
    out = subprocess.run([sys.executable, "-m", "cli.main", "standin", "calibrate", "--planner", "nope"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 2 and "unknown planner 'nope'" in out.stderr
