"""`meco demo`: the embedded service (SQLite, local workers, the offline stand-in) started in this process,
then a short run of tasks sent to it over HTTP: per family a new task (the LLM plans it), a similar one
(the S-Planner adapts the cached plan) and the same one again (served from the cache). It exits 1 only
if no task at all succeeded."""

from __future__ import annotations

import sys
import time

import httpx

from clients.embedded import serve_embedded

NEW_TRIES = 5


def _line(kind: str, task: dict) -> str:
    m = task.get("metrics") or {}
    return (f"{task['family']:13s} {kind:9s} {task['status']:9s} source {task.get('source') or '-':14s} "
            f"steps {len((task.get('plan') or {}).get('steps', [])):2d}  planning {m.get('planning_time_s', 0):6.2f} s"
            f"  sim {m.get('sim_time_s', 0):5.1f} s  LLM calls {m.get('llm_calls', 0):2d}  tokens "
            f"{m.get('prompt_tokens', 0) + m.get('completion_tokens', 0):6d}")


def run_demo(families: list[str], seed: int, wait_s: float = 600) -> int:
    from worker.settings import get_settings

    with serve_embedded(get_settings().model_copy(update={"port": 0})) as svc:
        return _demo(svc.url, svc.submit_key, families, seed, wait_s)


def _demo(url: str, key: str, families: list[str], seed: int, wait_s: float) -> int:
    solved = 0
    with httpx.Client(base_url=url, headers={"Authorization": f"Bearer {key}"}, timeout=wait_s + 30) as http:
        print(f"embedded service at {url} (OpenAPI at {url}/docs, dashboard at {url}/dashboard)")
        for family in families:
            for attempt in range(NEW_TRIES):  # the stand-in, like an LLM, fails some tasks
                spec = {"family": family, "scene_seed": seed + attempt}
                first = _finish(http, http.post("/v1/tasks", params={"wait": 60}, json=spec).json(), wait_s)
                print(_line("new", first), flush=True)
                if first["status"] == "succeeded":
                    break
            similar = http.post("/v1/scenarios", json={"family": family, "mode": "similar", "seed": seed}).json()
            second = _finish(http, http.post("/v1/tasks", params={"wait": 60}, json=similar).json(), wait_s)
            print(_line("similar", second), flush=True)
            third = _finish(http, http.post("/v1/tasks", params={"wait": 60}, json=similar).json(), wait_s)
            print(_line("same", third), flush=True)
            solved += sum(t["status"] == "succeeded" for t in (first, second, third))
        stats = http.get("/v1/cache/stats").json()["families"]
        for family in families:
            st = stats[family]
            print(f"{family}: cache {st['entries']}/{st['k']} entries, hits {st['hits']}, misses {st['misses']}, "
                  f"LLM calls {st['llm_calls']}, tokens {st['prompt_tokens'] + st['completion_tokens']}")
    return 0 if solved else 1


def _finish(http: httpx.Client, task: dict, wait_s: float) -> dict:
    deadline = time.monotonic() + wait_s
    while task.get("status") in ("queued", "running") and time.monotonic() < deadline:
        time.sleep(0.5)
        task = http.get(f"/v1/tasks/{task['id']}").json()
    if task.get("status") in ("queued", "running"):
        print(f"task {task['id']} did not finish within {wait_s} s", file=sys.stderr)
    return task
