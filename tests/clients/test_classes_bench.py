"""`meco bench classes`: the sampler's classes are the distinct context keys its draws get, counted as they come."""

from __future__ import annotations

from clients.classes_bench import format_table, run_classes_bench


def test_sort_draws_fall_into_its_eighteen_layouts_and_every_sandwich_is_its_own_class() -> None:
    out = run_classes_bench(["sort_cubes", "make_sandwich"], 240, progress=False)
    sort, sandwich = out["rows"]
    assert sort["classes"] == 18  # 3 cubes on the panels of their far lists: the layouts the README counts
    assert sandwich["classes"] == 240 and sandwich["paper"] == 1000  # no two of 240 draws share a class
    for row in out["rows"]:
        counts = [c for _, c in row["curve"]]
        assert counts == sorted(counts) and counts[-1] == row["classes"] and row["curve"][-1][0] == 240
    assert "make_sandwich" in format_table(out) and " 1000 " in format_table(out)
