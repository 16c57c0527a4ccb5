"""A hit is never a dead end, under load: 100 near copies of solved tasks, 50 of one Sort task and 50 of one Pack
task, each family's sent by 8 clients at once, each end succeeded or failed only after the LLM tried; and the
frequencies credited are exactly the successful reuses. One test file per family (test_hits_under_load_*.py), so
that the suite's workers run them side by side."""

from __future__ import annotations

import random
import time
from concurrent.futures import ThreadPoolExecutor

from tests.embedded import running_service

NEAR = 50  # per family: 100 in all, each an S-Planner run with its physics (about 2.5 s of a core)
CLIENTS = 8
JITTER = 0.0005  # [m] largest move of an object from the solved task: similar, never identical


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


def near_copies_end_served_or_after_the_llm(tmp_path, standin_url: str, family: str, scene_seed: int) -> None:  # noqa: ANN001
    with running_service(tmp_path, standin_url, local_workers=2) as svc:
        _check(svc, family, scene_seed)


def _check(svc, family: str, scene_seed: int) -> None:  # noqa: ANN001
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
