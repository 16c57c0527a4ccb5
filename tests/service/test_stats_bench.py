"""`meco bench stats` fills the jobs table with finished tasks that the tallies count exactly."""

from __future__ import annotations

from service.stats_bench import fill, format_table
from worker.storage import tallies
from worker.storage.session import make_engine


def test_the_filled_jobs_are_all_tallied(tmp_path) -> None:  # noqa: ANN001
    url = f"sqlite:///{tmp_path / 'meco.db'}"
    fill(url, 60, ["pack_grocery", "sort_cubes"])
    with make_engine(url).connect() as conn:
        read = tallies.read(conn)
    assert sum(t.n("tasks") for t in read.values()) == 60 and set(read) == {"pack_grocery", "sort_cubes"}
    assert sum(t.n("hits") + t.n("misses") + t.n("failed_reuses") for t in read.values()) == 60
    assert sum(t.cumulative(s)[-1][1] for t in read.values() for s in t.buckets) == 60
    out = {"rows": [{"jobs": 60, "fill_s": 0.1, "stats_s": 0.004, "metrics_s": 0.005, "hits": 40, "misses": 20}] * 2,
           "repeat": 5, "stats_ratio": 1.0, "metrics_ratio": 1.0}
    assert "ratio 60 / 60 jobs: stats 1.00" in format_table(out)
