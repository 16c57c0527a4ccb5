"""`meco demo`: the embedded service (SQLite, local workers, the offline stand-in) started in this process,
then a short run of tasks sent to it over HTTP: per family a new task (the LLM plans it, and it is offered to
the cache), a similar one (the S-Planner adapts the cached plan) and the same one again (served as identical).
It exits 1 only if no task at all succeeded."""

from __future__ import annotations

import sys
from typing import TypeGuard

from clients.sdk import MeCoClient, Timeout
from service.embedded import serve_embedded
from service.public import TaskPublic
from worker.storage.settings import get_settings

NEW_TRIES = 10  # Pack's calibrated stand-in succeeds about one time in four: ten tries fail together 7 % of the time


def _line(kind: str, task: TaskPublic) -> str:
    m = task.metrics
    steps = len(task.plan.steps) if task.plan else 0
    return (f"{task.family:13s} {kind:9s} {task.status:9s} source {task.source or '-':14s} steps {steps:2d}  "
            f"planning {m.planning_time_s if m else 0:6.2f} s  sim {m.sim_time_s if m else 0:5.1f} s  "
            f"LLM calls {m.llm_calls if m else 0:2d}  tokens {m.prompt_tokens + m.completion_tokens if m else 0:6d}")


def run_demo(families: list[str] | None, seed: int, wait_s: float = 600) -> int:
    """`families` None: every family the service has registered."""
    with serve_embedded(get_settings().model_copy(update={"port": 0})) as svc, \
            MeCoClient(svc.url, svc.submit_key, timeout_s=wait_s + 30) as client:
        return _demo(client, families, seed, wait_s)


def _run(client: MeCoClient, spec: dict, kind: str, wait_s: float, **options: object) -> TaskPublic | None:
    """One task to its end, printed; None if it did not end in time."""
    try:
        task = client.run(spec, timeout_s=wait_s, **options)
    except Timeout as e:
        print(e, file=sys.stderr)
        return None
    print(_line(kind, task), flush=True)
    return task


def _ok(task: TaskPublic | None) -> TypeGuard[TaskPublic]:
    return task is not None and task.status == "succeeded"


def _demo(client: MeCoClient, families: list[str] | None, seed: int, wait_s: float) -> int:
    url = client.url
    families = families or sorted(client.info()["k"])
    print(f"embedded service at {url} (OpenAPI at {url}/docs, dashboard at {url}/dashboard)")
    solved = 0
    for family in families:
        for attempt in range(NEW_TRIES):  # the stand-in, like an LLM, fails some tasks
            # search_cache off: the LLM plans it even if an earlier run left it in the cache (var/ persists)
            first = _run(client, {"family": family, "scene_seed": seed + attempt}, "new", wait_s,
                         search_cache=False)
            if _ok(first) and first.admitted:  # a success the cache kept (not longer than S_base): reusable next
                break
        similar = client.scenario(family, "near", seed)  # one cached task: S2 may find none
        solved += _ok(first) + _ok(_run(client, similar, "similar", wait_s)) + _ok(_run(client, similar, "same",
                                                                                         wait_s))
    stats = client.stats().families
    for family in families:
        st = stats[family]
        print(f"{family}: cache {st.entries}/{st.k} entries, hits {st.hits}, misses {st.misses}, "
              f"LLM calls {st.llm_calls}, tokens {st.prompt_tokens + st.completion_tokens}")
    return 0 if solved else 1
