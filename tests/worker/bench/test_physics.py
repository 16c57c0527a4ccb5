"""`meco bench physics` measures both timings on the same similar tasks, and the time-optimal one is shorter."""

from __future__ import annotations

from clients.interval import wilson
from worker.bench.physics import format_table, run_physics_bench


def test_the_physics_bench_compares_both_timings_on_the_same_task() -> None:
    out = run_physics_bench(["sort_cubes"], 1, wilson, progress=False)
    samples = {s["timing"]: s for s in out["samples"]}
    assert set(samples) == {"constant", "optimal"} and samples["constant"]["seed"] == samples["optimal"]["seed"]
    assert all(s["expert_success"] for s in samples.values())
    row = out["rows"][0]
    assert 0 < row["plan_sim_s_median_ratio"] < 1, "time-optimal trajectories are shorter than 0.5 rad/s ones"
    hit = samples["optimal"]
    assert (row["optimal"]["hit_over_physics_median"] is not None) == hit["similar_success"]
    assert hit["physics_wall_s"] > 0 and hit["plan_sim_s"] > 0
    assert "ratio" in format_table(out)
