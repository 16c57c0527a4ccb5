"""`meco bench search` compares like with like: the sizes' cache tables nest, and every size searches the same
hits and misses."""

from __future__ import annotations

from worker.bench.search import _store, format_table, run_search_bench, solved_tasks


def test_every_size_searches_the_same_tasks(tmp_path) -> None:  # noqa: ANN001
    out = run_search_bench(["sort_cubes"], [1, 3], queries=2, data_dir=tmp_path, workers=1, progress=False)
    small, large = out["rows"]
    assert (small["entries"], large["entries"]) == (1, 3)
    assert small["hits"] == large["hits"] == 2 and small["misses"] == large["misses"] == 2
    assert all(r[key] > 0 for r in out["rows"] for key in ("hit_s", "miss_s"))
    assert small["hit_s_ratio"] == 1.0 and large["hit_s_ratio"] == round(large["hit_s"] / small["hit_s"], 2)
    assert "sort_cubes" in format_table(out)
    tasks = solved_tasks("sort_cubes", 3, tmp_path / "bench", 1, False)  # kept from the run: solves nothing
    tables = []
    for n, k in ((1, 1), (3, 1), (3, 2)):
        (folder := tmp_path / f"db-{n}-{k}").mkdir()
        tables.append({t.id for t in _store(tasks[:n], folder, k).cache_table("sort_cubes")})
    assert tables[0] == tables[1] == {tasks[0].id} and tables[0] < tables[2]


def test_tables_past_the_solved_scenes_are_padded_outside_the_cache_table(tmp_path) -> None:  # noqa: ANN001
    tasks = solved_tasks("sort_cubes", 2, tmp_path / "bench", 1, False)
    (folder := tmp_path / "db").mkdir()
    store = _store(tasks, folder, 2, 50)
    table = store.global_table("sort_cubes")
    assert len(table) == 50 and len({t.exact_key for t in table}) == 50
    assert set(store.cache_ids("sort_cubes")) == {t.id for t in tasks}
    padded = [t for t in table if t.id not in {s.id for s in tasks}]
    assert {t.context_key for t in padded} <= {t.context_key for t in tasks}  # the layouts of the solved ones
