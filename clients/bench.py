"""MeCoBench against the service (paper, section 4): warm the cache with LLM-solved random tasks, generate
scenario tasks against it (POST /v1/scenarios), run each with MeCo and with plain LLM planning, and compare.
Everything goes over HTTP through the SDK, so the same run works on the embedded default or a deployment."""

from __future__ import annotations

import json
import statistics
import sys
import threading
from collections.abc import Callable, Iterable, Mapping
from concurrent.futures import ThreadPoolExecutor
from contextlib import AbstractContextManager
from dataclasses import asdict, dataclass
from typing import Any, Protocol

import numpy as np
from tqdm import tqdm

from clients.carry import FORGOTTEN, arm_finished, same_fill
from clients.interval import ratio_interval, wilson
from clients.runlog import RunLog, RunLogError
from clients.sdk import ClientError, MeCoClient, ServerError, scenario_task
from service.public import ABLATIONS, SCENARIO_ALIASES, SCENARIO_MODES, ScenarioPublic, TaskPublic

WARM_SEED = 10_000  # warm-up tasks use other seeds than the scenarios
WARM_TRIES = 6  # warm-up seeds tried per wanted cache entry: at the paper's rates (Pack 0.24 plain success) and with
# S > S_base refused, three per entry often filled nothing
TSTD_TAU = 5.0  # the paper's truncated std: drop values more than 5 std from the mean
ALIASES, MODES = SCENARIO_ALIASES, SCENARIO_MODES
# the no-selective ablations change what the warm-up admits, so each runs against a cache of its own (run_bench)
SAME_CACHE = ("no-similarity", "no-splanner", "no-continuous", "no-splanner-example")
# The paper's appendix A.2 case: no-selective against a cache warmed with copies of one task (its warm-up repeats
# one scene), beside no-selective's natural case (a warm-up of random scenes).
IDENTICAL = "no-selective-identical"
ENGINE_ABLATION = {IDENTICAL: "no-selective"}  # a bench method -> the engine's ablation it runs
# How test tasks meet the cache: read-only (every scenario meets the same warm cache; nothing admitted), or as a
# deployed cache would (run_deployed: admission on, in a fixed order, each method on its own copy)
PROTOCOLS = ("read-only", "deployed")
# Who plans the warm-up's tasks: the planner under test, or the family's expert (planner "expert", no LLM): "a
# cache an earlier deployment built", the only way to fill caches at the paper's k here (run_deployed)
FILLS = ("planner", "expert")
RATIO_KEYS = ("planning_time_s", "tokens", "llm_calls")  # the means a method is compared with plain's by
ALPHA_BANDS = (0.5, 0.6, 0.7, 0.8, 0.9, 1.0)  # the reference's score by band (Figure 2 tests alpha by interval)


@dataclass(frozen=True)
class Record:
    """One task of a run, as the service reported it."""

    id: str
    family: str
    scenario: str
    method: str  # "meco", "plain", or an ablation of MeCo (ABLATIONS)
    success: bool
    source: str
    planning_time_s: float
    llm_calls: int
    prompt_tokens: int
    completion_tokens: int
    reference: str | None = None  # the scenario's best reference when it was made (see ScenarioSimilarity)
    score: float | None = None  # its alpha or Pi score
    verdict: str = ""
    pair: int = -1  # the scenario task it ran (every method runs the same tasks): pairs methods by task
    llm_time_s: float = 0.0  # the LLM's share of planning_time_s, its modelled latency included
    sim_time_s: float = 0.0  # the twin's physics, outside planning_time_s
    modelled_llm_time_s: float = 0.0  # the latency model's part of llm_time_s (the stand-in's; 0 for a real LLM)

    @property
    def tokens(self) -> int:
        return self.prompt_tokens + self.completion_tokens

    @classmethod
    def of(cls, task: TaskPublic, scenario: str, method: str, made: ScenarioPublic | None = None,
           pair: int = -1) -> Record:
        m = task.metrics
        sim = made.similarity if made is not None else None
        return cls(task.id, task.family, scenario, method, task.status == "succeeded", task.source or "none",
                   m.planning_time_s if m else 0.0, m.llm_calls if m else 0, m.prompt_tokens if m else 0,
                   m.completion_tokens if m else 0, sim.reference if sim else None, sim.score if sim else None,
                   sim.verdict if sim else "", pair, m.llm_time_s if m else 0.0, m.sim_time_s if m else 0.0,
                   m.modelled_llm_time_s if m else 0.0)


def truncated_std(values: list[float], tau: float = TSTD_TAU) -> float:
    if len(values) < 2:
        return 0.0
    mean, std = statistics.fmean(values), statistics.pstdev(values)
    kept = [v for v in values if std == 0 or abs(v - mean) <= tau * std]
    return statistics.pstdev(kept) if len(kept) > 1 else 0.0


def summary(records: list[Record]) -> dict[str, Any]:
    """Success rate, planning time (mean, truncated std, p50, p95), LLM calls, tokens, share by source."""
    n = len(records)
    times = [r.planning_time_s for r in records]
    tokens = [float(r.tokens) for r in records]
    mean = statistics.fmean
    sources: dict[str, int] = {}
    for r in records:
        sources[r.source] = sources.get(r.source, 0) + 1
    p50, p95 = np.percentile(times, [50, 95]) if times else (0.0, 0.0)
    return {
        "tasks": n,
        "success_rate": round(sum(r.success for r in records) / n, 4) if n else 0.0,
        "successes": sum(r.success for r in records),
        "success_ci95": [round(v, 4) for v in wilson(sum(r.success for r in records), n)],
        "planning_time_s": {"mean": round(mean(times), 3) if n else 0.0, "tstd": round(truncated_std(times), 3),
                            "p50": round(float(p50), 3), "p95": round(float(p95), 3)},
        "llm_calls": {"mean": round(mean(r.llm_calls for r in records), 3) if n else 0.0},
        "prompt_tokens": {"mean": round(mean(r.prompt_tokens for r in records), 1) if n else 0.0},
        "completion_tokens": {"mean": round(mean(r.completion_tokens for r in records), 1) if n else 0.0},
        "tokens": {"mean": round(mean(tokens), 1) if n else 0.0, "tstd": round(truncated_std(tokens), 1)},
        "sources": {k: round(v / n, 3) for k, v in sorted(sources.items())},
        # Time read two ways: the LLM's (its modelled wait included) and the twin's own planning make up
        # planning_time_s; the twin's physics comes on top, and the sum is what a task took.
        "time_split_s": {"llm": round(mean(r.llm_time_s for r in records), 3) if n else 0.0,
                         "twin_planning": round(mean(r.planning_time_s - r.llm_time_s for r in records), 3) if n
                         else 0.0,
                         "physics": round(mean(r.sim_time_s for r in records), 3) if n else 0.0,
                         "sum": round(mean(r.planning_time_s + r.sim_time_s for r in records), 3) if n else 0.0},
    }


def compare(family: str, scenario: str, planner: str, records: list[Record],
            methods: tuple[str, ...] = ("meco", "plain")) -> list[dict[str, Any]]:
    """The result rows of one family and scenario, one per method; every row but plain's carries its ratios
    against plain, each mean's ratio with its 95 % bootstrap interval over the tasks both ran (`_ci95`)."""
    out = [{"family": family, "scenario": scenario, "method": method, "planner": planner,
            **summary([r for r in records if r.method == method])} for method in methods]
    p = next(r for r in out if r["method"] == "plain")
    plain = {r.pair: r for r in records if r.method == "plain"}
    for m in out:
        if m is p:
            continue
        m["success_rate_ratio"] = round(m["success_rate"] / p["success_rate"], 3) if p["success_rate"] else None
        pairs = [(r, plain[r.pair]) for r in records if r.method == m["method"] and r.pair in plain]
        for key in RATIO_KEYS:
            m[f"{key}_ratio"] = round(m[key]["mean"] / p[key]["mean"], 3) if p[key]["mean"] else None
            ci = ratio_interval([getattr(a, key) for a, _ in pairs], [getattr(b, key) for _, b in pairs])
            m[f"{key}_ratio_ci95"] = None if ci is None else [round(v, 3) for v in ci]
    return out


class Stopped(ClientError):
    """The run is stopping (Ctrl-C, SIGTERM, an error in another thread): no further item starts."""


_STOPPING = threading.Event()  # set by a stop; every parallel() in every thread starts no further item


def parallel(fn: Callable[[Any], Any], items: Iterable[Any], concurrency: int, bar: tqdm) -> list[Any]:
    """fn over items with `concurrency` of them at once, results in order, ticking the progress bar. A stop
    anywhere stops every parallel() of the run: the items in flight end (a task is waited for, so the log keeps
    it) and no other starts."""

    def step(item: Any) -> Any:
        if _STOPPING.is_set():
            raise Stopped
        out = fn(item)
        bar.update()
        return out

    pool = ThreadPoolExecutor(concurrency) if concurrency > 1 else None
    try:
        return list(pool.map(step, items)) if pool is not None else [step(item) for item in items]
    except BaseException:
        _STOPPING.set()  # before waiting below, so that the items in flight stop at their next item
        raise
    finally:  # the items not yet started are not, the ones in flight end first
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


def warm_up(client: MeCoClient, family: str, want: int, planner: str, concurrency: int, bar: tqdm,
            ablation: str | None = None, identical: bool = False, log: RunLog | None = None) -> dict[str, Any]:
    """Random tasks planned by the LLM and offered to the cache until the family's global table holds `want`
    entries (the LLM fails some, and S > S_base is refused), trying at most WARM_TRIES x want seeds. Counts the
    tasks that succeeded but were refused by selective caching, and why. `identical`: every try is the first
    seed's scene (the A.2 case: with no-selective, the cache fills with copies of one task). Each batch of seeds
    is logged before it runs, so that a resumed warm-up tries the seeds the stopped one did."""
    log = log if log is not None else RunLog()
    arm = ablation or ""
    if (warmed := log.get("warmed", arm, family)) is not None:
        return warmed
    seed, stop, n = WARM_SEED, WARM_SEED + WARM_TRIES * want, 0
    refused: dict[str, int] = {}
    options = {"ablation": ENGINE_ABLATION.get(ablation, ablation)} if ablation else {}
    while seed < stop:
        if (batch := log.get("warm-batch", arm, family, n)) is None:
            if (have := client.stats().families[family].global_table) >= want:
                break
            batch = log.put("warm-batch", arm, family, n, value=[seed, min(seed + max(concurrency, want - have),
                                                                           stop)])
        done = parallel(lambda s: log.task(client, ("warm", arm, family, s),
                                           {"family": family, "scene_seed": WARM_SEED if identical else s},
                                           memoize=True, search_cache=False, planner=planner, **options),
                        range(*batch), concurrency, bar)
        for t in done:
            if t.status == "succeeded" and t.admitted is False:
                why = ("S > S_base" if "S_base" in (t.admission or "") else
                       "duplicate" if "duplicate" in (t.admission or "") else t.admission or "unknown")
                refused[why] = refused.get(why, 0) + 1
        seed, n = batch[1], n + 1
    st = client.stats().families[family]
    value = {"wanted": want, "tried": seed - WARM_SEED, "global_table": st.global_table, "cache_entries": st.entries,
             "refused": refused}
    if (lost := log.get(FORGOTTEN, arm, family)) is not None and not same_fill(lost, value):
        raise RunLogError(f"{family}'s warm cache, filled again on this machine, is not the one the log's finished "
                          f"tasks met ({value}, the log: {lost}): the run cannot go on here")
    return log.put("warmed", arm, family, value=value)


def run_pairs(client: MeCoClient, made: list[ScenarioPublic], scenario: str, planner: str, concurrency: int,
              bar: tqdm, methods: tuple[str, ...] = ("meco", "plain"), admit: bool = False,
              log: RunLog | None = None) -> list[Record]:
    """Each task with MeCo, with plain LLM planning, and with each ablation of MeCo in `methods`: the cache read
    but left as it was, or with `admit` offered every result (the deployed protocol: run one at a time, in
    order, so that what each task meets is what the tasks before it left). Each is kept in `log` as it ends."""
    log = log if log is not None else RunLog()
    jobs = [(i, method) for i in range(len(made)) for method in methods]

    def one(job: tuple[int, str]) -> TaskPublic:
        i, method = job
        options: dict[str, Any] = {"memoize": False} if method == "plain" else {"memoize": True, "admit": admit}
        if method in ABLATIONS or method in ENGINE_ABLATION:
            options["ablation"] = ENGINE_ABLATION.get(method, method)
        task = scenario_task(made[i])
        return log.task(client, ("task", task.family, scenario, i, method), task.model_dump(), planner=planner,
                        **options)

    tasks = parallel(one, jobs, concurrency, bar)
    return [Record.of(t, scenario, method, made[i], i) for t, (i, method) in zip(tasks, jobs, strict=True)]


def make_scenarios(client: MeCoClient, family: str, mode: str, tasks: int,
                   log: RunLog | None = None) -> tuple[list[ScenarioPublic], list[str]]:
    """The scenario's tasks, seeds 0 to tasks - 1, and why the seeds that made none made none (a similar task
    the sampler did not draw within its budget: the cache is too small to be similar to); each kept in `log`."""
    log = log if log is not None else RunLog()
    for seed in range(tasks):
        if log.get("scenario", family, mode, seed) is None:
            got: dict[str, dict[str, Any] | str]
            try:
                got = {"made": client.make_scenario(family, mode, seed).model_dump(mode="json")}
            except ServerError as e:
                got = {"missing": f"seed {seed}: {e.detail}"}
            log.put("scenario", family, mode, seed, value=got)
    return scenarios_in(log, family, mode, tasks)


def scenarios_in(log: RunLog, family: str, mode: str, tasks: int) -> tuple[list[ScenarioPublic], list[str]]:
    """The scenario tasks the log holds for seeds 0 to tasks - 1, and why the others made none."""
    made, missing = [], []
    for seed in range(tasks):
        got = log.get("scenario", family, mode, seed) or {}
        if "made" in got:
            made.append(ScenarioPublic.model_validate(got["made"]))
        elif "missing" in got:
            missing.append(got["missing"])
    return made, missing


def by_band(records: list[Record]) -> list[dict[str, Any]]:
    """MeCo's success and LLM calls by the band of the reference's alpha (high overlap) when it was made."""
    out = []
    for lo, hi in zip(ALPHA_BANDS, ALPHA_BANDS[1:], strict=False):
        rs = [r for r in records if r.method == "meco" and r.score is not None and "alpha" in r.verdict
              and lo <= r.score < hi + (1e-9 if hi == 1.0 else 0.0)]
        if rs:
            out.append({"family": rs[0].family, "scenario": rs[0].scenario, "alpha": f"[{lo:.1f}, {hi:.1f}"
                        + ("]" if hi == 1.0 else ")"), "tasks": len(rs),
                        "success_rate": round(sum(r.success for r in rs) / len(rs), 3),
                        "successes": sum(r.success for r in rs),
                        "llm_calls": round(statistics.fmean(r.llm_calls for r in rs), 3),
                        "s_planner_alone": round(sum(r.source == "s_planner" for r in rs) / len(rs), 3)})
    return out


Warm = int | Mapping[str, int]  # the warm cache's size: one for every family, or each family's (its k)


def wanted(warm: Warm, family: str) -> int:
    return warm if isinstance(warm, int) else warm[family]


class Stores(Protocol):
    """Copies of the warm service's store (an embedded service's database file): `keep` takes one as the store is
    now, `start(name)` serves a new service from it, so an arm meets the warm cache without an import that
    re-validates every entry (at k, Sandwich's 700 entries, that is a solve each)."""

    def keep(self) -> None: ...

    def kept_here(self) -> bool:
        """Whether a kept copy is on this machine (a run carried here with its log only has none)."""
        ...

    def start(self, name: str) -> AbstractContextManager[MeCoClient]: ...


def warm_planner(fill: str, planner: str) -> str:
    """The planner of the warm-up's tasks (FILLS)."""
    return "expert" if _checked((fill,), FILLS, "fill") == ["expert"] else planner


def run_bench(client: MeCoClient, families: list[str], scenarios: list[str], tasks: int, warm: Warm,
              planner: str = "central", concurrency: int = 2, progress: bool | None = None,
              ablations: tuple[str, ...] = (), own_cache: Callable[[str], Any] | None = None,
              protocol: str = PROTOCOLS[0], log: RunLog | None = None, fill: str = FILLS[0],
              stores: Stores | None = None) -> dict[str, Any]:
    """Per family: warm once, then per scenario `tasks` scenario tasks, each with MeCo, plain planning and
    every ablation of `ablations` that reads the same cache. A no-selective ablation changes what the warm-up
    admits: `own_cache(name)` gives a context manager of a client of an empty service of that name, warmed with
    that ablation, which then runs the same scenario tasks (one service per such ablation). `protocol`
    "deployed" runs run_deployed instead. Every step is kept in `log` (RunLog) and the results are made from it,
    so a resumed run reports what an uninterrupted one would. `fill` (FILLS) says who plans the warm-up; `stores`
    (the deployed protocol): copies of the warm store for the arms, instead of export and import."""
    _checked((protocol,), PROTOCOLS, "protocol")
    _STOPPING.clear()  # a run starts: a stop of an earlier one in this process is over
    filler = warm_planner(fill, planner)
    scenarios = _checked(tuple(ALIASES.get(s, s) for s in scenarios), MODES, "scenario", " (or S1, S2, S3)")
    _checked(ablations, (*ABLATIONS, *ENGINE_ABLATION), "ablation")
    log = log if log is not None else RunLog()
    if protocol == "deployed":
        if own_cache is None:
            raise ValueError("the deployed protocol runs each method on a service of its own: give own_cache")
        return run_deployed(client, own_cache, families, scenarios, tasks, warm, planner, concurrency, progress,
                            ablations, log, filler, stores)
    show = sys.stderr.isatty() if progress is None else progress
    own = tuple(a for a in ablations if a not in SAME_CACHE) if own_cache is not None else ()
    order = method_order(PROTOCOLS[0], tuple(a for a in ablations if a in SAME_CACHE or a in own))
    methods = tuple(m for m in order if m not in own)
    per_task = len(methods) + len(own)
    total = sum((1 + len(own)) * wanted(warm, f) for f in families) + len(families) * per_task * tasks * len(scenarios)
    with tqdm(total=total, desc="meco bench", disable=not show, unit="task") as bar:
        for family in families:
            bar.set_postfix_str(f"{family} warm-up")
            warm_up(client, family, wanted(warm, family), filler, concurrency, bar, log=log)
            for mode in scenarios:
                bar.set_postfix_str(f"{family} {mode}")
                made, why = make_scenarios(client, family, mode, tasks, log)
                bar.update(per_task * len(why))
                run_pairs(client, made, mode, planner, concurrency, bar, methods, log=log)
        for ablation in own:
            if own_cache is None:  # own is empty without it
                break
            with own_cache(ablation) as other:
                for family in families:
                    bar.set_postfix_str(f"{family} warm-up, {ablation}")
                    warm_up(other, family, wanted(warm, family), filler, concurrency, bar, ablation,
                            ablation == IDENTICAL, log)
                    for mode in scenarios:
                        run_pairs(other, scenarios_in(log, family, mode, tasks)[0], mode, planner, concurrency, bar,
                                  (ablation,), log=log)
    return {**results_of(log, families, scenarios, tasks, planner, order), "fill": filler}


def method_order(protocol: str, ablations: tuple[str, ...]) -> tuple[str, ...]:
    """The methods a run of `protocol` with `ablations` reports, in its order (the ones reading the warm cache,
    then those on a cache of their own)."""
    same = tuple(a for a in ablations if a in SAME_CACHE)
    own = tuple(a for a in ablations if a not in SAME_CACHE)
    return ("meco", "plain", *same, *own) if protocol == PROTOCOLS[0] else ("plain", "meco", *same, *own)


def results_of(log: RunLog, families: list[str], scenarios: list[str], tasks: int, planner: str,
               methods: tuple[str, ...]) -> dict[str, Any]:
    """The run's results from what its log holds: all of them after a whole run, the finished ones of a stopped
    run (each result row says how many tasks it has)."""
    records, warmed, missing, bands, results, same = [], {}, {}, [], [], {}
    for (arm, family), value in log.items("warmed"):
        warmed[f"{family} {arm}" if arm else family] = value
    complete = True  # every scenario made (or known not to be) and every task of every method finished
    for family in families:
        held = {mode: scenarios_in(log, family, mode, tasks) for mode in scenarios}  # read once, used twice
        if said := same_draws({mode: made for mode, (made, _) in held.items()}):
            same[family] = said
        for mode in scenarios:
            made, why = held[mode]
            if why:
                missing[f"{family} {mode}"] = why
            recs = [Record.of(TaskPublic.model_validate(done), mode, method, made[i], i)
                    for i in range(len(made)) for method in methods
                    if (done := log.get("done", "task", family, mode, i, method)) is not None]
            complete &= len(made) + len(why) == tasks and len(recs) == len(made) * len(methods)
            records += recs
            bands += by_band(recs)
            results += compare(family, mode, planner, recs, methods)
    return {"results": results, "warm": warmed, "alpha_bands": bands, "scenarios_not_made": missing,
            "same_draws": same,
            "methods": list(methods), "tasks": [asdict(r) for r in records], "complete": complete}


def same_draws(made: Mapping[str, list[ScenarioPublic]]) -> list[str]:
    """Where two scenario tasks of a family are one scene (two scenarios, or two seeds of one), said so: their
    results are then not independent."""
    seen: dict[str, list[str]] = {}
    for mode, tasks in made.items():
        for m in tasks:
            if m.task is not None:
                seen.setdefault(json.dumps(m.task.model_dump(), sort_keys=True), []).append(f"{mode} seed {m.seed}")
    return [" = ".join(where) for where in seen.values() if len(where) > 1]


def kept_run(log: RunLog, families: list[str], scenarios: list[str], tasks: int, planner: str, protocol: str,
             ablations: tuple[str, ...], fill: str = FILLS[0]) -> dict[str, Any]:
    """What run_bench returns, from what its log holds and without running anything (--report-only): the
    results, the protocol, who filled the warm cache and what each copy of it held."""
    out = {**results_of(log, families, [ALIASES.get(s, s) for s in scenarios], tasks, planner,
                        method_order(protocol, ablations)), "fill": warm_planner(fill, planner)}
    if protocol == "deployed":
        out.update(protocol="deployed", copies=_copies_in(log))
    return out


def _copies_in(log: RunLog) -> dict[str, dict[str, Any]]:
    """What each arm's copy of the warm cache held when it started and after its tasks, as the log keeps it."""
    copies: dict[str, dict[str, Any]] = {}
    for (method, family), value in log.items("copied"):
        copies.setdefault(method, {})[family] = dict(value)
    for (method, family), value in log.items("after"):
        copies.setdefault(method, {}).setdefault(family, {})["entries_after"] = value
    return copies


def _checked(args: tuple[str, ...], valid: tuple[str, ...], what: str, also: str = "") -> list[str]:
    bad = [a for a in args if a not in valid]
    if bad:
        raise ValueError(f"unknown {what} {', '.join(bad)}; valid: {', '.join(valid)}{also}")
    return list(args)


def run_deployed(client: MeCoClient, own_cache: Callable[[str], Any], families: list[str], scenarios: list[str],
                 tasks: int, warm: Warm, planner: str = "central", concurrency: int = 2,
                 progress: bool | None = None, ablations: tuple[str, ...] = (),
                 log: RunLog | None = None, filler: str | None = None, stores: Stores | None = None) -> dict[str, Any]:
    """The deployed protocol (issue 24): the cache warmed once on `client` (an admin's; its tasks planned by
    `filler`, the planner under test by default) and every scenario's tasks made against it; plain planning runs
    them there (it neither reads nor writes the cache); each method of MeCo meets a copy of the warm cache on a
    service of its own (`stores.start(method)`, the warm store copied; without `stores`, `own_cache(method)`, an
    admin's client, the warm cache exported and imported, every entry re-validated) and runs every task with
    admission on, one
    at a time, families and scenarios in order, so that LFU, selective caching and the cache's growth act as in
    a deployment, and every method sees the same tasks in the same order. A no-selective ablation warms its own
    copy instead, as it admits differently. Scenarios and ablations are run_bench's, checked there."""
    log = log if log is not None else RunLog()
    show = sys.stderr.isatty() if progress is None else progress
    arms = ("meco", *(a for a in ablations if a in SAME_CACHE))
    own = tuple(a for a in ablations if a not in SAME_CACHE)
    total = sum((1 + len(own)) * wanted(warm, f) for f in families) + \
        len(families) * (1 + len(arms) + len(own)) * tasks * len(scenarios)  # the warm-ups may need more
    with tqdm(total=total, desc="meco bench (deployed)", disable=not show, unit="task") as bar:
        filler = filler or planner
        for family in families:
            bar.set_postfix_str(f"{family} warm-up")
            warm_up(client, family, wanted(warm, family), filler, concurrency, bar, log=log)
            for mode in scenarios:
                bar.update((1 + len(arms) + len(own)) * len(make_scenarios(client, family, mode, tasks, log)[1]))
        if stores is not None:
            stores.keep()  # before plain runs on the warm service: its jobs are no part of the copies

        def one_arm(method: str) -> None:
            if method != "plain" and arm_finished(log, method, families):
                return  # its results are in the log (and its store may be on another machine: clients/carry.py)
            if method == "plain":  # on the warm service: it neither reads nor writes the cache the copies are of
                for family in families:
                    for mode in scenarios:
                        run_pairs(client, scenarios_in(log, family, mode, tasks)[0], mode, planner, 1, bar,
                                  ("plain",), log=log)
                return
            copy = stores is not None and method not in own
            with stores.start(method) if copy else own_cache(method) as arm:  # type: ignore[union-attr]
                for family in families:
                    if method in own:
                        bar.set_postfix_str(f"{family} warm-up, {method}")
                        warm_up(arm, family, wanted(warm, family), filler, concurrency, bar, method,
                                method == IDENTICAL, log)
                    elif copy:  # what the copy held when it started (logged once: a resumed arm holds more)
                        if log.get("copied", method, family) is None:
                            log.put("copied", method, family,
                                    value={"copied": arm.stats().families[family].global_table})
                    else:
                        bar.set_postfix_str(f"{family} warm cache, {method}")
                        _copied(log, client, arm, method, family)
                for family in families:
                    for mode in scenarios:
                        bar.set_postfix_str(f"{family} {mode} {method}")
                        run_pairs(arm, scenarios_in(log, family, mode, tasks)[0], mode, planner, 1, bar, (method,),
                                  admit=True, log=log)
                for family, st in arm.stats().families.items():
                    if family in families:
                        log.put("after", method, family, value=st.entries)

        # The arms are independent (plain on the warm service, each other on a service of its own, each arm's tasks
        # one at a time): `concurrency` arms at once.
        parallel(one_arm, ("plain", *arms, *own), concurrency, tqdm(disable=True))
    return {**results_of(log, families, scenarios, tasks, planner, ("plain", *arms, *own)), "protocol": "deployed",
            "copies": _copies_in(log), "fill": filler}


def _copied(log: RunLog, warm: MeCoClient, arm: MeCoClient, method: str, family: str) -> dict[str, int]:
    """The warm cache of `family` exported from `warm` and imported into `arm` (once: the log keeps the import's
    job and what it added and refused)."""
    if (done := log.get("copied", method, family)) is not None:
        return done
    if (job := log.get("import-job", method, family)) is None:
        job = log.put("import-job", method, family, value=arm.import_cache(warm.export_cache(family)))
    out = arm.wait_import(job)
    return log.put("copied", method, family, value={"imported": len(out.imported), "refused": len(out.refused)})


def format_table(backend: str, results: list[dict[str, Any]]) -> str:
    lines = [f"LLM backend: {backend}",
             f"{'family':13} {'scenario':10} {'method':6} {'tasks':>5} {'success':>7} {'time s':>8} {'p95':>7} "
             f"{'calls':>6} {'tokens':>8} {'tstd':>7}  sources"]
    for r in results:
        lines.append(f"{r['family']:13} {r['scenario']:10} {r['method']:6} {r['tasks']:5d} {r['success_rate']:7.2f} "
                     f"{r['planning_time_s']['mean']:8.2f} {r['planning_time_s']['p95']:7.2f} "
                     f"{r['llm_calls']['mean']:6.1f} {r['tokens']['mean']:8.0f} {r['tokens']['tstd']:7.0f}  "
                     + ", ".join(f"{k} {v:.0%}" for k, v in r["sources"].items()))
        if r["method"] != "plain":
            lines.append(f"{'':13} {'':10} {'ratio':6} {'':5} {_ratio(r['success_rate_ratio'], 7)} "
                         f"{_ratio(r['planning_time_s_ratio'], 8)} {'':7} {_ratio(r['llm_calls_ratio'], 6)} "
                         f"{_ratio(r['tokens_ratio'], 8)}   ({r['method']} / plain)")
    return "\n".join(lines)


def _ratio(v: float | None, width: int) -> str:
    """A ratio in the terminal's table; '-' where plain's value is 0 and the ratio has no value."""
    return f"{'-' if v is None else f'{v:.2f}':>{width}}"
