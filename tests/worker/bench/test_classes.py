"""`meco bench classes`: the sampler's classes are the distinct context keys its draws get, counted as they come."""

from __future__ import annotations

from clients.paper import PAPER
from worker.bench.classes import format_table, run_classes_bench


def test_sort_draws_fall_into_its_24_layouts_and_sandwiches_into_fewer_classes_than_draws() -> None:
    out = run_classes_bench(["sort_cubes", "make_sandwich"], 240, PAPER["scenario_classes"]["families"], progress=False)
    sort, sandwich = out["rows"]
    assert sort["classes"] == 24  # 3 cubes in 3 of MeCoBench's 4 regions: 4 x 3 x 2
    # 247 side assignments x 4 recipes: 240 draws share some classes and still find most of them new
    assert 150 < sandwich["classes"] < 240 and sandwich["paper"] == 1000
    for row in out["rows"]:
        counts = [c for _, c in row["curve"]]
        assert counts == sorted(counts) and counts[-1] == row["classes"] and row["curve"][-1][0] == 240
    assert "make_sandwich" in format_table(out) and " 1000 " in format_table(out)
