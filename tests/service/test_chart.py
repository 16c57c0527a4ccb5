"""The dashboard's chart puts each minute at its time: a gap stays a gap, and the hit-rate line breaks there."""

from __future__ import annotations

import re
from dataclasses import dataclass

from service.chart import chart


@dataclass(frozen=True)
class Point:
    minute: int
    tokens_saved: int
    hit_rate: float | None


def test_minutes_are_placed_by_their_time_and_a_gap_breaks_the_line() -> None:
    svg = chart("sort_cubes", [Point(600, 10, 0.5), Point(601, 20, 1.0), Point(610, 0, 0.0)])
    xs = {int(m): float(x) for m, x in re.findall(r'<circle class="rate" data-minute="(\d+)"[^>]* cx="([\d.]+)"', svg)}
    assert abs((xs[610] - xs[601]) - 9 * (xs[601] - xs[600])) < 1.0  # nine minutes apart, not one step
    assert svg.count("<polyline") == 2  # 600-601, then 610 alone after the quiet minutes
    assert "10:00" in svg and "10:10 UTC" in svg
