"""A hit is never a dead end, under load: 100 near copies of one solved task, sent by 8 clients at once, each end
succeeded or failed only after the LLM tried; and the frequencies credited are exactly the successful reuses."""

from __future__ import annotations

import random
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from tests.embedded import running_service

NEAR = 100
CLIENTS = 8
JITTER = 0.0005  # [m] largest move of an object from the solved task: similar, never identical


@pytest.fixture(scope="module")
def svc(tmp_path_factory, standin_url):
    with running_service(tmp_path_factory.mktemp("load"), standin_url, local_workers=2) as s:
        yield s


def _near(spec: dict, rng: random.Random) -> dict:
    objects = {n: {"position": [p["position"][0] + rng.uniform(-JITTER, JITTER),
                                p["position"][1] + rng.uniform(-JITTER, JITTER), p["position"][2]],
                   "yaw": p["yaw"]} for n, p in spec["objects"].items()}
    return {k: v for k, v in spec.items() if k != "scene_seed"} | {"objects": objects}


def _run(svc, body: dict) -> dict:  # noqa: ANN001
    with svc.client() as c:
        task = c.post("/v1/tasks", params={"wait": 60}, json=body).json()
        while task["status"] in ("queued", "running"):
            time.sleep(0.5)
            task = c.get(f"/v1/tasks/{task['id']}").json()
    return task


@pytest.mark.parametrize(("family", "scene_seed"), [("sort_cubes", 4), ("pack_grocery", 2)])
def test_near_copies_from_eight_clients_end_served_or_after_the_llm(svc, family: str, scene_seed: int) -> None:
    solved = _run(svc, {"family": family, "scene_seed": scene_seed})
    assert solved["status"] == "succeeded", solved["error"]
    rng = random.Random(scene_seed)
    bodies = [_near(solved["spec"], rng) for _ in range(NEAR)]
    with ThreadPoolExecutor(CLIENTS) as pool:
        tasks = list(pool.map(lambda b: _run(svc, b), bodies))
    for t in tasks:
        assert t["reference_task"] is not None and t["source"] != "identical", t["id"]
        assert t["status"] == "succeeded" or t["metrics"]["llm_calls"] > 0, t["error"]
    with svc.client() as c:
        stats = c.get("/v1/cache/stats").json()["families"][family]
        entries = c.get("/v1/cache/entries", params={"family": family, "limit": 500}).json()["data"]
    reused = sum(t["status"] == "succeeded" for t in tasks)
    assert stats["hits"] == reused and stats["failed_reuses"] == NEAR - reused
    assert sum(e["frequency"] for e in entries) == reused + stats["global_hits"]
