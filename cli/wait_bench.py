"""`meco bench wait`: the round trip of an identical task's `?wait` through the SDK on the embedded default, with
the worker's end notice (the default) beside the former polling of the job row every 0.2 s (the notice switched
off), measured in the same run on the same task."""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from clients.sdk import MeCoClient
from service.embedded import serve_embedded
from worker.storage.settings import Settings

MODES: dict[str, dict[str, bool | float]] = {"notice": {"wait_notify": True},
                                              "polling": {"wait_notify": False, "wait_poll_s": 0.2}}
TARGET_P50_S = 0.03  # an identical hit through the SDK (issue: a hit as fast as its physics)


SEEDS_TRIED = 10  # scene seeds tried for the first solve (the stand-in fails some tasks, as an LLM does)


def _round_trips(settings: Settings, family: str, scene_seed: int, n: int) -> tuple[int, list[float], list[float]]:
    """Solve a task of `family` once (so it is cached; from `scene_seed` on, the first seed that succeeds), then
    time `n` identical submissions, each answered through ?wait: the seed, the round trips, and the jobs' own
    times (row written to result committed, from the task's timestamps)."""
    with serve_embedded(settings) as svc, MeCoClient(svc.url, svc.submit_key) as client:
        for seed in range(scene_seed, scene_seed + SEEDS_TRIED):
            spec = {"family": family, "scene_seed": seed}
            if client.run(spec).status == "succeeded":
                break
        else:
            raise RuntimeError(f"no {family} task of scene seeds {scene_seed} to {seed} was solved")
        times, jobs = [], []
        for _ in range(n):
            t0 = time.perf_counter()
            task = client.run(spec)
            times.append(time.perf_counter() - t0)
            if task.source != "identical":
                raise RuntimeError(f"an identical task was served as {task.source}, not from the cache")
            if task.finished_at is None:  # a task client.run returned has ended
                raise TypeError(f"task {task.id} is {task.status} without finished_at")
            jobs.append(task.finished_at - task.created_at)
    return seed, times, jobs


def run_wait_bench(base: Settings, family: str, scene_seed: int, n: int) -> dict:
    rows = {}
    for mode, update in MODES.items():
        settings = base.model_copy(update={"data_dir": Path(tempfile.mkdtemp(prefix=f"meco-wait-{mode}-")),
                                           "database_url": "", "redis_url": "", "port": 0,
                                           "bootstrap_admin_key": False, **update})
        scene_seed, times, jobs = _round_trips(settings, family, scene_seed, n)  # the next mode: the same task
        rows[mode] = {"p50_s": round(statistics.median(times), 4), "p95_s": round(_p95(times), 4), "n": n,
                      "job_p50_s": round(statistics.median(jobs), 4),
                      "beyond_job_p50_s": round(statistics.median(t - j for t, j in zip(times, jobs, strict=True)), 4)}
    ratio = rows["notice"]["p50_s"] / rows["polling"]["p50_s"]
    return {"family": family, "scene_seed": scene_seed, "rows": rows, "p50_ratio_notice_over_polling": round(ratio, 3),
            "target_p50_s": TARGET_P50_S, "meets_target": rows["notice"]["p50_s"] <= TARGET_P50_S}


def _p95(values: list[float]) -> float:
    return sorted(values)[min(len(values) - 1, round(0.95 * (len(values) - 1)))]


def format_table(out: dict) -> str:
    lines = [f"identical {out['family']} task (scene seed {out['scene_seed']}), SDK run() = POST ?wait, "
             f"{out['rows']['notice']['n']} round trips per mode",
             f"{'mode':<10}{'p50 s':>10}{'p95 s':>10}{'job p50 s':>12}{'rest p50 s':>12}"]
    for mode, row in out["rows"].items():
        lines.append(f"{mode:<10}{row['p50_s']:>10.4f}{row['p95_s']:>10.4f}{row['job_p50_s']:>12.4f}"
                     f"{row['beyond_job_p50_s']:>12.4f}")
    lines.append(f"{'ratio':<10}{out['p50_ratio_notice_over_polling']:>10.3f}   (notice / polling, p50)")
    lines.append("job: the row written to its result committed (the worker's part); rest: the round trip beyond it "
                 "(HTTP, the answer's wake-up, reading and sending the plan)")
    lines.append(f"target p50 <= {out['target_p50_s']} s: {'met' if out['meets_target'] else 'NOT met'}")
    return "\n".join(lines)
