"""The API on the embedded default (SQLite, local worker processes), over real HTTP."""

from __future__ import annotations

import math
import re
import time
from importlib.metadata import version

import pytest

from service.security import create_key
from sim.families import load

SORT = load("sort_cubes")


def _objects(seed: int = 3) -> dict:
    return {n: {"position": list(p.position), "yaw": p.yaw} for n, p in SORT.sample(seed).objects.items()}


def test_keys_are_required_and_roles_are_checked(embedded) -> None:
    with embedded.client() as c:
        missing = c.get("/v1/tasks/x", headers={"Authorization": ""})
        assert missing.status_code == 401 and "missing API key" in missing.json()["detail"]
        wrong = c.get("/v1/tasks/x", headers={"Authorization": "Bearer meco_not-a-key"})
        assert (wrong.status_code, wrong.json()["detail"]) == (401, "unknown API key")
        forbidden = c.delete("/v1/cache/entries/x")
        assert (forbidden.status_code, forbidden.json()["detail"]) == (403, "this call needs an admin key")
    with embedded.client(embedded.admin_key) as c:
        assert c.delete("/v1/cache/entries/x").status_code == 404


@pytest.mark.parametrize(("body", "field", "text"), [
    ({"family": "sort_cubes"}, "body", "exactly one of scene_seed and objects"),
    ({"family": "sort_cubes", "scene_seed": 1, "objects": _objects()}, "body", "exactly one"),
    ({"family": "no_such_family", "scene_seed": 1}, "family", "sort_cubes"),
    ({"family": "sort_cubes", "objects": {**_objects(), "red_ball": {"position": [0, 0.5, 0.2]}}}, "body",
     "objects: unknown name(s) red_ball"),
    ({"family": "sort_cubes", "objects": dict(list(_objects().items())[:2])}, "body", "objects: missing"),
    ({"family": "sort_cubes", "objects": {**_objects(), "blue_square": {"position": [5.0, 0.5, 0.2]}}}, "body",
     "objects.blue_square.position: x=5 is outside the table"),
    ({"family": "sort_cubes", "objects": {**_objects(), "blue_square": {"position": [0.1, 0.5]}}},
     "position", "at least 3"),
    ({"family": "sort_cubes", "scene_seed": -1}, "scene_seed", "greater than or equal"),
    ({"family": "sort_cubes", "scene_seed": 1, "planner": "gpt"}, "planner", "central"),
    ({"family": "sort_cubes", "scene_seed": 1, "obstacles": {"wall": {"position": [0, 0.5, 0.3]}}}, "body",
     "obstacles: unknown name(s) wall"),
    ({"family": "sort_cubes", "scene_seed": 1, "constraints": ["x" * 200]}, "constraints", "at most 128"),
    ({"family": "sort_cubes", "scene_seed": 1, "colour": "red"}, "colour", "Extra inputs"),
])
def test_bad_tasks_get_a_422_naming_the_field(embedded, body, field, text) -> None:
    with embedded.client() as c:
        r = c.post("/v1/tasks", json=body)
    assert r.status_code == 422, r.text
    errors = r.json()["detail"]
    assert any(field in [str(x) for x in e["loc"]] and text in e["msg"] for e in errors), errors


def test_non_finite_numbers_are_refused(embedded) -> None:
    objects = _objects()
    objects["blue_square"]["position"][0] = math.nan
    with embedded.client() as c:
        r = c.post("/v1/tasks", content=f'{{"family": "sort_cubes", "objects": {objects}}}'.replace("'", '"')
                   .replace("nan", "NaN"), headers={"Content-Type": "application/json"})
    assert r.status_code == 422
    assert any("finite" in e["msg"] for e in r.json()["detail"])


def test_a_task_is_planned_and_its_plan_read_back(embedded) -> None:
    with embedded.client() as c:
        r = c.post("/v1/tasks", params={"wait": 0}, json={"family": "sort_cubes", "scene_seed": 3})
        assert r.status_code == 202 and r.json()["status"] == "queued"
        task_id = r.json()["id"]
        done = c.post("/v1/tasks", params={"wait": 60}, json={"family": "sort_cubes", "objects": _objects(3)})
        assert done.status_code == 200, done.text
        task = c.get(f"/v1/tasks/{task_id}").json()
        assert task["status"] in ("queued", "running", "succeeded")
    body = done.json()
    assert body["status"] == "succeeded" and body["source"] in ("llm", "identical", "s_planner")
    steps = body["plan"]["steps"]
    assert steps and all(set(s) == {"actions", "waypoints", "trajectory"} for s in steps)
    first = steps[0]
    assert set(first["actions"]) == {"Alice", "Bob", "Chad"}
    assert any(a.startswith("PICK") for a in first["actions"].values())
    traj = first["trajectory"]
    n = len(traj["joint_names"])
    assert n > 12 and all(len(p["q"]) == n for p in traj["points"])
    assert [p["t"] for p in traj["points"]] == sorted(p["t"] for p in traj["points"])
    m = body["metrics"]
    assert set(m) == {"planning_time_s", "search_time_s", "splanner_time_s", "llm_time_s", "modelled_llm_time_s",
                      "motion_planning_time_s",
                      "sim_time_s", "validation_time_s", "reused_phases", "replanned_phases", "llm_calls",
                      "prompt_tokens", "completion_tokens"}


def test_unknown_task_is_404(embedded) -> None:
    with embedded.client() as c:
        r = c.get("/v1/tasks/0123456789abcdef")
        empty = c.get("/v1/tasks/", follow_redirects=False)
    assert (r.status_code, r.json()["detail"]) == (404, "no task 0123456789abcdef")
    assert empty.status_code == 404  # an empty id names no task; no redirect to another route


def test_a_viewer_key_reads_the_cache_and_submits_nothing(embedded) -> None:
    viewer = create_key(embedded.runtime.sessions, "viewer")
    with embedded.client(viewer) as c:
        assert c.get("/v1/cache/entries").status_code == 200
        assert c.get("/v1/cache/stats").status_code == 200
        refused = c.post("/v1/tasks", json={"family": "sort_cubes", "scene_seed": 1})
        assert refused.status_code == 403 and "viewer" in refused.json()["detail"]


@pytest.mark.parametrize(("params", "text"), [
    ({"push_link": 30}, "params.push_link: 30 is outside"),
    ({"push_link": 12.5}, "params.push_link: 12.5 must be a whole number"),
    ({"twist": 1.0}, "params: unknown name(s) twist"),
])
def test_bad_scene_parameters_get_a_422_naming_them(embedded, params, text) -> None:
    spec = {"family": "move_rope", "objects": {"rope": {"position": [-1.25, 0.5, 0.2]}}, "params": params}
    with embedded.client() as c:
        r = c.post("/v1/tasks", json=spec)
        seeded = c.post("/v1/tasks", json={"family": "move_rope", "scene_seed": 1, "params": {"push_link": 9}})
    assert r.status_code == 422 and text in r.text
    assert seeded.status_code == 422 and "a scene_seed draws the scene parameters" in seeded.text


def test_cache_entries_stats_and_admin_delete(embedded) -> None:
    with embedded.client() as c:
        done = c.post("/v1/tasks", params={"wait": 60}, json={"family": "sort_cubes", "scene_seed": 5}).json()
        assert done["status"] == "succeeded"
        again = c.post("/v1/tasks", params={"wait": 60}, json={"family": "sort_cubes", "scene_seed": 5}).json()
        assert (again["source"], again["metrics"]["llm_calls"], again["metrics"]["sim_time_s"]) == ("identical", 0, 0)
        assert again["legacy_source"] == "cache" and again["search"]["used"] == again["reference_task"]
        other = c.post("/v1/tasks", params={"wait": 60}, json={"family": "sort_cubes", "scene_seed": 6}).json()
        miss = c.get(f"/v1/tasks/{other['id']}").json()["search"]  # a miss says which tasks it tested and why
        assert miss["used"] is None and miss["summary"].startswith("miss: nearest ")
        assert miss["candidates"] and all(" differ" in t["reason"] and not t["similar"] for t in miss["candidates"])
        entries = c.get("/v1/cache/entries", params={"family": "sort_cubes"}).json()
        ids = {e["id"] for e in entries["data"]}
        assert again["reference_task"] in ids and entries["count"] == len(entries["data"])
        ref = c.get(f"/v1/cache/entries/{again['reference_task']}").json()
        assert ref["frequency"] >= 1 and ref["in_cache_table"] and ref["plan"]["steps"]
        stats = c.get("/v1/cache/stats").json()["families"]["sort_cubes"]
        assert stats["hits"] >= 1 and stats["global_table"] == entries["count"]
        assert stats["frequency_sum"] == stats["hits"] + stats["global_hits"]
        assert stats["planning_time_s"]["identical"]["count"] >= 1
        metrics = c.get("/metrics").text  # summed in SQL, not from the stats: the two must agree
        at = 'family="sort_cubes",tenant="default"'
        assert f'meco_llm_calls_total{{{at}}} {float(stats["llm_calls"])}' in metrics
        assert f'meco_cache_global_table{{{at}}} {float(stats["global_table"])}' in metrics
        for result in ("hit", "miss"):
            want = float(stats[f"{result}es" if result == "miss" else "hits"])
            labels = f'family="sort_cubes",result="{result}",tenant="default"'
            assert f'meco_cache_requests_total{{{labels}}} {want}' in metrics
        identical = stats["planning_time_s"]["identical"]
        assert (f'meco_planning_seconds_count{{family="sort_cubes",source="identical",tenant="default"}} '
                f'{float(identical["count"])}') in metrics
        assert identical["p50"] <= identical["p95"] and stats["near_misses"] >= 0
        other_entry = next(i for i in ids if i != again["reference_task"])
        assert c.post(f"/v1/cache/entries/{other_entry}/pin").status_code == 403  # a submit key pins nothing
    with embedded.client(embedded.admin_key) as c:
        pinned = c.post(f"/v1/cache/entries/{other_entry}/pin").json()
        assert pinned["pinned"] and pinned["in_cache_table"] and pinned["id"] == other_entry
        assert c.post("/v1/cache/entries/0123abcd/pin").status_code == 404
        listed = {e["id"]: e["pinned"] for e in c.get("/v1/cache/entries", params={"family": "sort_cubes"})
                  .json()["data"]}
        assert listed[other_entry] and not listed[again["reference_task"]]
        top = c.get("/v1/cache/stats").json()["top_entries"]["sort_cubes"][0]
        assert (top["id"], top["pinned"]) == (other_entry, True)  # pinned first, whatever its frequency
        assert "pinned</span>" in c.get("/dashboard").text
        assert not c.post(f"/v1/cache/entries/{other_entry}/unpin").json()["pinned"]
        assert c.delete(f"/v1/cache/entries/{again['reference_task']}").status_code == 204
        assert c.get(f"/v1/cache/entries/{again['reference_task']}").status_code == 404


def test_scenarios_are_jobs_that_come_back_ready_to_submit(embedded) -> None:
    with embedded.client() as c:
        accepted = c.post("/v1/scenarios", json={"family": "pack_grocery", "mode": "random", "seed": 4})
        assert accepted.status_code == 202 and accepted.json()["status"] == "queued"
        made = c.post("/v1/scenarios", params={"wait": 60},
                      json={"family": "pack_grocery", "mode": "random", "seed": 4}).json()
        assert (made["status"], made["mode"], made["seed"]) == ("succeeded", "random", 4)
        spec = made["task"]
        assert spec["objects"] == {n: p.to_dict() for n, p in load("pack_grocery").sample(4).objects.items()}
        deadline = time.monotonic() + 60
        while (first := c.get(f"/v1/scenarios/{accepted.json()['id']}").json())["status"] != "succeeded":
            assert time.monotonic() < deadline and first["status"] != "failed", first
            time.sleep(0.1)
        assert first["task"] == spec
        assert c.post("/v1/tasks", json=spec).status_code == 202
        bad = c.post("/v1/scenarios", json={"family": "pack_grocery", "mode": "sideways"})
        assert bad.status_code == 422 and bad.json()["detail"][0]["loc"][-1] == "mode"
        bad = c.post("/v1/scenarios", json={"family": "pack_grocery", "mode": "random", "sampler": "mine"})
        assert bad.status_code == 422 and bad.json()["detail"][0]["loc"][-1] == "sampler"
        roco = c.post("/v1/scenarios", params={"wait": 60},
                      json={"family": "sort_cubes", "mode": "S1", "seed": 4, "sampler": "rocobench"}).json()
        assert roco["sampler"] == "rocobench" and made["sampler"] == "mecobench"
        assert roco["task"]["objects"] == {n: p.to_dict() for n, p in
                                           load("sort_cubes").draw(4, "rocobench").objects.items()}


def test_health_readiness_and_metrics(embedded) -> None:
    with embedded.client() as c:
        assert c.get("/healthz").json() == {"status": "ok", "checks": {}}
        ready = c.get("/readyz")
        assert ready.status_code == 200 and ready.json()["checks"] == {"database": "ok", "workers": "ok"}
        text = c.get("/metrics").text
    assert 'meco_cache_k{family="sort_cubes",tenant="default"} 50.0' in text
    names = [line.split()[2] for line in text.splitlines() if line.startswith("# TYPE")]
    assert len(names) == len(set(names))  # one family of series a name
    for twin in ("meco_cache_hits_total", "meco_prompt_tokens_total"):  # the same numbers as a labelled series
        assert twin not in text
    assert f'meco_build_info{{llm_model="meco-standin",version="{version("meco")}"}} 1.0' in text
    def answered(scrape: str, route: str, status: int) -> float:  # requests timed under a route's template
        found = re.findall(rf'^meco_http_request_duration_seconds_count\{{method="GET",route="{re.escape(route)}",'
                           rf'status="{status}"\}} (\S+)$', scrape, re.MULTILINE)
        return float(found[0]) if found else 0.0

    assert answered(text, "/readyz", 200) >= 1
    with embedded.client() as c:
        c.get("/v1/tasks/no-such-task")
        again = c.get("/metrics").text
    assert answered(again, "/v1/tasks/{job_id}", 404) == answered(text, "/v1/tasks/{job_id}", 404) + 1
    assert "no-such-task" not in again


def test_openapi_lists_the_routes(embedded) -> None:
    with embedded.client() as c:
        paths = c.get("/openapi.json").json()["paths"]
    assert {"/v1/tasks", "/v1/tasks/{job_id}", "/v1/scenarios", "/v1/cache/stats", "/v1/cache/entries",
            "/v1/cache/entries/{entry_id}", "/healthz", "/readyz", "/metrics", "/dashboard"} <= set(paths)
