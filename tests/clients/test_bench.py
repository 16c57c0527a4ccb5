"""A small MeCoBench end to end over HTTP on the embedded service: the report's numbers are recomputed from the
tasks' own metrics (GET /v1/tasks/{id}), the Markdown carries the JSON's numbers, the figures are PNGs."""

from __future__ import annotations

import argparse
import json
import re
import statistics
from contextlib import contextmanager

import png
import pytest
from tqdm import tqdm

from cli.commands import bench as bench_command
from cli.commands.bench import meco_as
from clients.bench import IDENTICAL, format_table, run_bench, same_draws, warm_up
from clients.interval import rate_text, ratio_interval, wilson
from clients.report import extensions_line, header, write
from clients.sdk import MeCoClient
from clients.sweep import run_sweep
from clients.sweep import write as write_sweep
from service.public import ScenarioPublic, TaskPublic
from tests.embedded import running_service


def _png_size(path) -> tuple[int, int]:  # noqa: ANN001
    w, h, _, _ = png.Reader(filename=str(path)).read()
    return w, h


@pytest.fixture(scope="module")
def report(tmp_path_factory, standin_url):
    with running_service(tmp_path_factory.mktemp("bench"), standin_url, local_workers=2) as svc, \
            MeCoClient(svc.url, svc.submit_key) as client:
        run = run_bench(client, ["sort_cubes"], ["S1", "S2"], tasks=2, warm=2, concurrency=2, progress=False)
        tasks = {t["id"]: client.get(t["id"]) for t in run["tasks"]}
        meta = header(client.info(), client.url)
    return {"meta": meta, "planner": "central", "tasks_per_scenario": 2, "warm_per_family": 2, **run}, tasks


def test_report_numbers_are_the_tasks_own(report) -> None:
    rep, tasks = report
    assert [(r["scenario"], r["method"]) for r in rep["results"]] == [
        ("random", "meco"), ("random", "plain"), ("similar", "meco"), ("similar", "plain")]
    for row in rep["results"]:
        mine = [tasks[t["id"]] for t in rep["tasks"] if (t["scenario"], t["method"]) == (row["scenario"],
                                                                                            row["method"])]
        assert len(mine) == row["tasks"] == 2
        assert row["success_rate"] == sum(t.status == "succeeded" for t in mine) / 2
        assert row["planning_time_s"]["mean"] == round(statistics.fmean(t.metrics.planning_time_s for t in mine), 3)
        assert row["tokens"]["mean"] == round(statistics.fmean(
            t.metrics.prompt_tokens + t.metrics.completion_tokens for t in mine), 1)
        assert row["llm_calls"]["mean"] == round(statistics.fmean(t.metrics.llm_calls for t in mine), 3)
        assert sum(row["sources"].values()) == pytest.approx(1.0)
        split = row["time_split_s"]  # the LLM's part and the twin's own planning, then its physics on top
        assert split["llm"] == round(statistics.fmean(t.metrics.llm_time_s for t in mine), 3)
        assert split["physics"] == round(statistics.fmean(t.metrics.sim_time_s for t in mine), 3) > 0
        assert split["sum"] == round(statistics.fmean(t.metrics.planning_time_s + t.metrics.sim_time_s
                                                      for t in mine), 3)
        assert split["llm"] + split["twin_planning"] == pytest.approx(row["planning_time_s"]["mean"], abs=2e-3)
        for t in mine:
            assert t.memoize == (row["method"] == "meco") and (t.admit is False or not t.memoize)
    for t in rep["tasks"]:  # S2: sampled tasks Pi holds for, each naming the cache entry it holds against
        if t["scenario"] == "similar":
            assert t["reference"] and t["score"] > 0 and t["verdict"] == "every object stays in its region", str(t)
            if t["method"] == "meco":
                assert tasks[t["id"]].reference_task == t["reference"]
    similar_meco = rep["results"][2]
    assert similar_meco["llm_calls"]["mean"] == 0 and similar_meco["tokens_ratio"] == 0
    assert similar_meco["tokens_ratio_ci95"] == [0.0, 0.0]  # no MeCo task spent a token: every resample says 0
    for row in rep["results"]:  # every ratio with its paired interval, or none where plain's mean is 0
        for key in ("planning_time_s", "tokens", "llm_calls"):
            ratio, ci = row.get(f"{key}_ratio"), row.get(f"{key}_ratio_ci95")
            if row["method"] == "plain" or ratio is None:
                assert ci is None
            else:
                assert ci is not None and ci[0] <= ratio + 1e-3 and ratio - 1e-3 <= ci[1], (key, row)
    assert rep["warm"]["sort_cubes"]["cache_entries"] == rep["warm"]["sort_cubes"]["global_table"] == 2


def test_report_files(report, tmp_path) -> None:
    rep, _ = report
    paths = write(tmp_path, rep)
    assert sorted(p.name for p in paths) == ["figure.png", "planning_time.png", "report.json", "report.md",
                                            "success_rate.png", "tokens.png"]
    assert json.loads((tmp_path / "report.json").read_text()) == json.loads(json.dumps(rep))
    md = (tmp_path / "report.md").read_text()
    assert rep["meta"]["llm_backend"] in md and rep["meta"]["date"] in md
    assert rep["meta"]["extensions"] == {"more_references": 2, "lfu_aging_hits": 0}  # the test service's settings
    assert "our extensions on, beyond the paper's MeCo: more_references 2" in md
    assert "- sort_cubes: tau none (Pi), eps 0.05" in md and "standin_error_rate" in md  # the knobs it ran with
    for row in rep["results"]:
        t = row["planning_time_s"]
        lo, hi = row["success_ci95"]
        assert lo <= row["success_rate"] <= hi and row["successes"] == round(row["success_rate"] * row["tasks"])
        cells = (f"| {row['success_rate']:.2f} [{lo:.2f}, {hi:.2f}] of {row['tasks']} | {t['mean']:.2f} / "
                 f"{t['tstd']:.2f} / {t['p50']:.2f} / {t['p95']:.2f} |")
        assert cells in md, cells
    assert len(re.findall(r"^\| MeCo / plain \|", md, flags=re.M)) == 2
    for row in rep["results"]:
        if row["method"] != "plain" and row["tokens_ratio"] is not None:
            lo, hi = row["tokens_ratio_ci95"]
            assert f"| {row['tokens_ratio']:.2f} [{lo:.2f}, {hi:.2f}] |" in md
    assert "paired percentile bootstrap (2000 resamples of the tasks, seed 0)" in md
    for row in rep["results"]:
        t = row["time_split_s"]
        assert f"| {t['llm']:.2f} / {t['twin_planning']:.2f} / {t['physics']:.2f} / {t['sum']:.2f} |" in md
    w, h = _png_size(tmp_path / "figure.png")
    assert w > 300 and h > 2 * w  # one family: a column of three panels
    assert _png_size(tmp_path / "tokens.png")[1] < h


def test_sweep_runs_and_plots(tmp_path, standin_url) -> None:
    @contextmanager
    def service(k: int):
        with running_service(tmp_path / "data", standin_url, local_workers=2, cache_k={"sort_cubes": k}) as svc, \
                MeCoClient(svc.url, svc.submit_key) as client:
            yield client

    (tmp_path / "data").mkdir()
    sweep = run_sweep(service, "sort_cubes", [3, 1], tasks=3, scenario="similar", progress=False)
    assert [r["k"] for r in sweep["rows"]] == [1, 3] and sweep["warm_entries"] >= 3
    assert [r["cache_entries"] for r in sweep["rows"]] == [1, 3]
    assert all(r["tasks"] == 3 for r in sweep["rows"]) and sweep["plain"]["llm_calls"]["mean"] > 0
    assert sweep["rows"][1]["tokens"]["mean"] <= sweep["rows"][0]["tokens"]["mean"]
    paths = write_sweep(tmp_path / "out", sweep)
    assert [p.name for p in paths] == ["sweep.json", "sweep.md", "sweep.png"]
    assert _png_size(paths[2])[0] > 1000


def test_meco_bench_runs_the_papers_meco_unless_asked_for_our_extensions() -> None:
    assert meco_as(argparse.Namespace(extensions=False)) == {"more_references": 0, "lfu_aging_hits": 0}
    assert meco_as(argparse.Namespace(extensions=True)) == {}
    assert extensions_line({"extensions": {"more_references": 0, "lfu_aging_hits": 0}}).startswith(
        "MeCo as the paper has it")


class _Warming:
    """The bench's view of a service during a warm-up: what it was asked to plan, and a global table that grows
    by each admitted task (no physics: this checks the bench's orchestration, not the service)."""

    def __init__(self) -> None:
        self.asked: list[tuple[dict, dict]] = []

    def stats(self):  # noqa: ANN201
        table = argparse.Namespace(global_table=len(self.asked), entries=min(2, len(self.asked)))
        return argparse.Namespace(families={"sort_cubes": table})

    def submit(self, spec: dict, **options):  # noqa: ANN003, ANN201
        self.asked.append((spec, options))
        return argparse.Namespace(id=str(len(self.asked)))

    def wait(self, task_id: str, poll_s: float) -> TaskPublic:
        spec, options = self.asked[int(task_id) - 1]
        return TaskPublic(id=task_id, status="succeeded", family="sort_cubes", planner="central", spec=spec,
                          memoize=options["memoize"], admitted=True, admission="admitted", created_at=0.0)


@pytest.mark.parametrize(("ablation", "identical", "scenes"), [
    ("no-selective", False, 3), (IDENTICAL, True, 1)])
def test_the_a2_case_warms_its_cache_with_copies_of_one_task(ablation, identical, scenes) -> None:  # noqa: ANN001
    client = _Warming()
    out = warm_up(client, "sort_cubes", 3, "central", 1, tqdm(disable=True), ablation, identical=identical)
    assert out["global_table"] == 3 and len({spec["scene_seed"] for spec, _ in client.asked}) == scenes
    assert {o["ablation"] for _, o in client.asked} == {"no-selective"} and all(
        not o["search_cache"] and o["memoize"] for _, o in client.asked)


def test_the_interval_of_a_rate_is_wilsons() -> None:
    assert wilson(0, 0) == (0.0, 1.0)
    lo, hi = wilson(16, 30)  # 0.533: Wilson's interval 0.361 to 0.698
    assert (round(lo, 3), round(hi, 3)) == (0.361, 0.698)
    assert wilson(30, 30)[1] == 1.0 and wilson(30, 30)[0] > 0.88 and wilson(0, 30)[0] == 0.0
    assert rate_text(16, 30) == "0.53 [0.36, 0.70] of 30"


def test_a_ratios_interval_resamples_tasks_so_that_pairs_stay_together() -> None:
    base = [10.0, 200.0, 35.0, 80.0, 5.0, 120.0]
    halved = [v / 2 for v in base]
    assert ratio_interval(halved, base) == pytest.approx((0.5, 0.5))  # paired: hard and easy tasks cancel
    shuffled = halved[3:] + halved[:3]  # the same values, no longer on their own tasks
    lo, hi = ratio_interval(shuffled, base)
    assert lo < 0.5 < hi and hi - lo > 0.3  # the same ratio of means, now with the tasks' spread in it
    assert ratio_interval(shuffled, base) == (lo, hi)  # seeded
    assert ratio_interval([1.0], [2.0]) is None and ratio_interval([1.0, 2.0], [0.0, 0.0]) is None
    with pytest.raises(ValueError, match="equal lengths"):
        ratio_interval([1.0, 2.0], [1.0])


def test_the_terminal_table_prints_an_undefined_ratio_as_a_dash_not_zero() -> None:
    def row(method: str, rate: float) -> dict:
        return {"family": "sort_cubes", "scenario": "random", "method": method, "tasks": 5, "success_rate": rate,
                "planning_time_s": {"mean": 1.0, "p95": 1.0}, "llm_calls": {"mean": 0.0},
                "tokens": {"mean": 0.0, "tstd": 0.0}, "sources": {"llm": 1.0}}
    meco = {**row("meco", 1.0), "success_rate_ratio": None, "planning_time_s_ratio": 0.5, "llm_calls_ratio": None,
            "tokens_ratio": None}
    ratio_line = format_table("stand-in", [meco, row("plain", 0.0)]).splitlines()[3]
    assert ratio_line.split()[:3] == ["ratio", "-", "0.50"] and "0.00" not in ratio_line


def test_the_deployed_protocol_gives_each_method_a_copy_of_the_warm_cache_and_admits(tmp_path, standin_url) -> None:
    """Issue 24's protocol: the warm cache exported once and imported into MeCo's own service, whose tasks then
    run one at a time with admission on; plain planning runs the same tasks on the warm service."""
    after: list = []

    @contextmanager
    def own_cache(name: str):
        with running_service(tmp_path / name, standin_url, local_workers=1) as svc, \
                MeCoClient(svc.url, svc.admin_key) as arm:
            yield arm
            after.append(arm.stats().families["sort_cubes"])

    with running_service(tmp_path / "warm", standin_url, local_workers=2) as svc, \
            MeCoClient(svc.url, svc.admin_key) as client:
        run = run_bench(client, ["sort_cubes"], ["S1", "S2"], tasks=2, warm=2, concurrency=2, progress=False,
                        own_cache=own_cache, protocol="deployed")
        warm = client.stats().families["sort_cubes"]
        plain = [client.get(t["id"]) for t in run["tasks"] if t["method"] == "plain"]
    assert run["protocol"] == "deployed" and run["methods"] == ["plain", "meco"]
    assert run["copies"]["meco"]["sort_cubes"]["imported"] == run["warm"]["sort_cubes"]["global_table"] >= 1
    assert warm.global_table == run["warm"]["sort_cubes"]["global_table"]  # plain planning added nothing there
    assert len(plain) == 4 and all(not t.memoize for t in plain)
    (copy,) = after  # one service for MeCo, every one of its tasks searched its copy of the cache
    assert copy.hits + copy.misses + copy.failed_reuses == 4
    assert copy.hits + copy.failed_reuses >= 2  # the S2 tasks were made similar to the warm cache: both found it
    assert copy.entries == run["copies"]["meco"]["sort_cubes"]["entries_after"] >= warm.entries
    # Admission on: every hit credited its reference in the copy (a read-only run credits none).
    assert copy.frequency_sum == warm.frequency_sum + copy.hits + copy.global_hits
    meco, plain_pairs = ({(t["scenario"], t["pair"]) for t in run["tasks"] if t["method"] == m} for m in ("meco",
                                                                                                        "plain"))
    assert meco == plain_pairs and len(meco) == 4  # paired: the same scenario tasks


def test_two_scenario_tasks_of_one_scene_are_said_to_be_one() -> None:
    def made(mode: str, seed: int, x: float) -> ScenarioPublic:
        spec = {"family": "sort_cubes", "objects": {"blue_square": {"position": [x, 0.5, 0.1], "yaw": 0.0}}}
        return ScenarioPublic(id=f"{mode}{seed}", status="succeeded", family="sort_cubes", mode=mode, seed=seed,
                              task=spec, created_at=0.0)

    assert same_draws({"random": [made("random", 0, 0.1)], "dissimilar": [made("dissimilar", 0, 0.2)]}) == []
    assert same_draws({"random": [made("random", 0, 0.1), made("random", 1, 0.3)],
                       "dissimilar": [made("dissimilar", 0, 0.3)]}) == ["random seed 1 = dissimilar seed 0"]


def test_meco_bench_sweep_serves_every_k_from_the_store_the_warm_up_filled(monkeypatch, tmp_path) -> None:
    """Each k restarts the embedded service: on the one data dir, so every k meets the warm cache (a fresh dir a
    start gave every k an empty cache, and the sweep measured plain planning seven times)."""
    dirs = []

    @contextmanager
    def recorded(settings):  # noqa: ANN001
        dirs.append(settings.data_dir)
        yield argparse.Namespace(url="http://127.0.0.1:9", submit_key="k", admin_key="k")

    def sweep_of(service, family, ks, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003
        for k in [0, *ks]:
            with service(k):
                pass
        raise SystemExit(0)

    monkeypatch.setattr(bench_command, "serve_embedded", recorded)
    monkeypatch.setattr(bench_command, "run_sweep", sweep_of)
    args = argparse.Namespace(url=None, family="sort_cubes", k="1,5", tasks=1, scenario="random", planner="roco",
                              concurrency=1, fill="expert", seed=0, llm_latency="model", out=None, json=False)
    with pytest.raises(SystemExit):
        bench_command.sweep(args)
    assert len(dirs) == 3 and len(set(dirs)) == 1
