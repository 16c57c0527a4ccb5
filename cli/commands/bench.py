"""`meco bench` and `meco bench sweep`: MeCoBench against the service at --url or the embedded one."""

from __future__ import annotations

import argparse
import contextlib
import datetime as dt
import json
import platform
import signal
import sys
import tempfile
import time
from collections.abc import Iterator
from functools import partial
from pathlib import Path
from typing import Any

from cli.stores import KeptStores, seeded
from cli.wait_bench import format_table as format_wait
from cli.wait_bench import run_wait_bench
from clients.alpha_figure import plot as plot_alpha
from clients.bench import PROTOCOLS, SAME_CACHE, format_table, kept_run, run_bench
from clients.interval import wilson
from clients.paper import PAPER, SCALES, run_paper
from clients.paper import markdown as paper_markdown
from clients.report import code, header, warm_text, write
from clients.runlog import LOG_NAME, RUN_DIR, RunLog, RunLogError
from clients.sdk import MeCoClient
from clients.shift_bench import format_table as format_shift
from clients.shift_bench import plot as plot_shift
from clients.shift_bench import run_shift_bench
from clients.sweep import markdown, run_sweep
from clients.sweep import write as write_sweep
from service.embedded import serve_embedded
from service.stats_bench import format_table as format_stats
from service.stats_bench import run_stats_bench
from sim.families import ALL
from worker.bench.alpha import format_table as format_alpha
from worker.bench.alpha import run_alpha_bench
from worker.bench.classes import format_table as format_classes
from worker.bench.classes import run_classes_bench
from worker.bench.physics import format_table as format_physics
from worker.bench.physics import run_physics_bench
from worker.bench.search import format_table as format_search
from worker.bench.search import run_search_bench
from worker.storage.models import DEFAULT_TENANT
from worker.storage.settings import DB_NAME, get_settings


def bench(args: argparse.Namespace) -> int:
    sub = {"sweep": sweep, "physics": physics, "search": search, "shift": shift, "wait": wait, "stats": stats,
           "paper": paper, "alpha": alpha, "classes": classes}
    if getattr(args, "bench_command", None) in sub:
        return sub[args.bench_command](args)
    ablations = tuple(a for a in (args.ablations or "").split(",") if a)

    if _unknown_protocol(args, "meco bench"):
        return 2
    deployed = args.protocol == "deployed"
    params = {"command": "bench", "families": args.families, "scenarios": args.scenarios, "tasks": args.tasks,
              "warm": args.warm, "planner": args.planner, "ablations": args.ablations, "protocol": args.protocol,
              "seed": args.seed, "extensions": args.extensions, "llm_latency": args.llm_latency, "url": args.url,
              "fill": args.fill}
    if (log := _log(args, params)) is None:
        return 2

    def own_cache(name: str, copy_of: str | None = None) -> contextlib.AbstractContextManager[MeCoClient]:
        """An embedded service of its own, empty (the ablation without selective caching warms it) or started
        from `copy_of`'s kept store (the deployed protocol's copies of the warm cache), as an admin."""
        return _service(args, None, admin=deployed, data_dir=seeded(partial(_data_dir, args), name, copy_of),
                        standin_latency=args.llm_latency, **meco_as(args))

    if any(a.startswith("no-selective") for a in ablations) and args.url:
        print("meco bench: the no-selective ablations need a cache of their own, so they run on the embedded "
              "service only; skipped with --url", file=sys.stderr)
    if deployed and args.url:
        print("meco bench: the deployed protocol runs each method on a copy of the warm cache of its own, so it "
              "runs on the embedded service only; drop --url", file=sys.stderr)
        return 2
    with _service(args, None, admin=deployed, data_dir=None if args.url else _data_dir(args, "warm"),
                  standin_latency=args.llm_latency, **meco_as(args)) as client:
        info = client.info()
        meta = header(info, client.url)
        if args.url:  # a deployment: whose cache and stats the bench's tasks enter, and whose latency model
            meta["tenant"] = client.stats().tenant
            meta["latency_note"] = ("--llm-latency had no effect: the service's own LLM (or stand-in) and its "
                                    "latency model, in the backend line, applied")
            if meta["tenant"] in (None, DEFAULT_TENANT):
                whose = "an operator's" if meta["tenant"] is None else f"tenant {DEFAULT_TENANT}'s"
                print(f"meco bench: this key is {whose}: the warm-up enters that cache and every task counts in its "
                      "stats and on its dashboard. To keep bench traffic apart, use a key of a tenant of its own "
                      "(meco keys create --role admin --tenant bench)", file=sys.stderr)
        families = args.families.split(",") if args.families else sorted(info["k"])  # every family it serves
        warm = _warm(args.warm, info["k"], families)
        if args.report_only:
            run = kept_run(log, families, args.scenarios.split(","), args.tasks, args.planner, args.protocol,
                           ablations if not args.url else tuple(a for a in ablations if a in SAME_CACHE), args.fill)
        else:
            run = run_bench(client, families, args.scenarios.split(","), args.tasks, warm, args.planner,
                            args.concurrency, ablations=ablations, own_cache=None if args.url else own_cache,
                            protocol=args.protocol, log=log, fill=args.fill,
                            stores=None if args.url else KeptStores(own_cache, partial(_data_dir, args), "warm"))
    report = {"meta": meta, "planner": args.planner, "tasks_per_scenario": args.tasks, "warm_per_family": warm,
              **run}
    if args.out:
        for path in write(Path(args.out), report):
            print(path, file=sys.stderr)
    print(json.dumps(report) if args.json else format_table(meta["llm_backend"], report["results"]))
    return 0


def sweep(args: argparse.Namespace) -> int:
    if args.url:
        print("meco bench sweep restarts the service with each k, so it runs on the embedded service; drop --url",
              file=sys.stderr)
        return 2
    ks = [int(k) for k in args.k.split(",")]
    store = Path(tempfile.mkdtemp(prefix="meco-sweep-"))  # one store: every k's service meets the warm cache

    def service(k: int) -> contextlib.AbstractContextManager[MeCoClient]:
        return _service(args, {args.family: k}, data_dir=store, standin_latency=args.llm_latency)

    out = run_sweep(service, args.family, ks, args.tasks, args.scenario, args.planner, args.concurrency,
                    fill=args.fill)
    if args.out:
        for path in write_sweep(Path(args.out), out):
            print(path, file=sys.stderr)
    print(json.dumps(out) if args.json else markdown(out))
    return 0


def paper(args: argparse.Namespace) -> int:
    if args.url:
        print("meco bench paper starts an embedded service per planner; drop --url", file=sys.stderr)
        return 2
    scaled(args)
    if _unknown_protocol(args, "meco bench paper"):
        return 2
    families = args.families.split(",") if args.families else sorted(ALL)
    params = {"command": "paper", "families": families, "tasks": args.tasks, "warm": args.warm,
              "planners": args.planners, "protocol": args.protocol, "seed": args.seed, "extensions": args.extensions,
              "llm_latency": args.llm_latency, "fill": args.fill}
    if (log := _log(args, params)) is None:
        return 2

    def service(name: str, copy_of: str | None = None) -> contextlib.AbstractContextManager[MeCoClient]:
        return _service(args, None, admin=args.protocol == "deployed",
                        data_dir=seeded(partial(_data_dir, args), name, copy_of), standin_latency=args.llm_latency,
                        **meco_as(args))

    # SIGTERM (a session's end, `kill`) stops the run as Ctrl-C does: the time it ran is kept, and --resume goes on
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    t0 = time.monotonic()
    if not args.report_only:  # what each part of a run ran: its code and when (a run resumed in parts)
        log.put("part", len(log.items("part")), value={"code": code(), "started": dt.datetime.now(dt.UTC).isoformat(
            timespec="seconds"), "host": platform.node()})
    with service("info") as client:
        meta = header(client.info(), client.url)
    warm = _warm(args.warm, meta["k"], families)
    try:
        out = run_paper(service, families, args.tasks, warm, args.planners.split(","), args.concurrency,
                        protocol=args.protocol, log=log, report_only=args.report_only, fill=args.fill,
                        stores=lambda planner: KeptStores(service, partial(_data_dir, args), f"{planner}-warm",
                                                          f"{planner}-"),
                        present=lambda name: (_data_dir(args, name) / DB_NAME).exists())
    finally:  # a stopped run's time counts too: the report gives the time of every part of a resumed run
        if not args.report_only:
            log.put("wall", len(log.items("wall")), value=round(time.monotonic() - t0, 1))
    walls = [v for _, v in log.items("wall")]
    parts = [v for _, v in log.items("part")]
    out.update(meta=meta, wall_s=round(sum(walls), 1), wall_parts_s=walls, parts=parts)
    head = [f"- LLM backend: **{meta['llm_backend']}**", f"- machine: {meta['machine']['host']}, "
            f"{meta['machine']['cpus']} CPUs; date {meta['date']}; wall time {out['wall_s']} s"
            + (f" in {len(walls)} parts (a run resumed)" if len(walls) > 1 else ""),
            *(["- parts: " + "; ".join(f"{p['started']} on {p['host']}, code {p['code']}" for p in parts)]
              if len(parts) > 1 else []),
            f"- {args.tasks} tasks per family and scenario, a warm cache of {warm_text(warm)}; planners "
            f"{args.planners} (the paper's ablations with {PAPER['table1']['planner']}); protocol {args.protocol}; "
            f"the paper: {PAPER['source']}"]
    if not out["complete"]:
        head.append("- **a partial report**: what the run kept under --out holds so far; each cell says how many "
                    "tasks it has")
    text = paper_markdown(out, head)
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        (Path(args.out) / "paper.json").write_text(json.dumps(out, indent=1))
        (Path(args.out) / "paper.md").write_text(text)
        for planner, run in out["runs"].items():  # Figure 3's rows per planner, and its own tables
            write(Path(args.out) / planner, {"meta": meta, "planner": planner, "tasks_per_scenario": args.tasks,
                                             "warm_per_family": warm, **run})
        print(Path(args.out) / "paper.md", file=sys.stderr)
    print(json.dumps(out) if args.json else text)
    return 0


def physics(args: argparse.Namespace) -> int:
    families = args.families.split(",") if args.families else sorted(ALL)
    out = run_physics_bench(families, args.tasks, wilson)
    print(json.dumps(out) if args.json else format_physics(out))
    return 0


def search(args: argparse.Namespace) -> int:
    families = args.families.split(",") if args.families else sorted(ALL)
    out = run_search_bench(families, [int(n) for n in args.entries.split(",")], args.queries,
                           get_settings().data_dir, args.workers, solved=args.solved)
    print(json.dumps(out) if args.json else format_search(out))
    return 0


def alpha(args: argparse.Namespace) -> int:
    out = run_alpha_bench(args.family, args.pairs, args.references, get_settings().data_dir, args.workers)
    return _finish(args, "alpha", out, plot_alpha, format_alpha)


def _finish(args: argparse.Namespace, name: str, out: dict[str, Any], plot: Any, table: Any) -> int:
    """A bench's end: `<name>.json` and `<name>.png` under --out, then its table (or its JSON) on stdout."""
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        (Path(args.out) / f"{name}.json").write_text(json.dumps(out, indent=1))
        print(plot(out, Path(args.out) / f"{name}.png"), file=sys.stderr)
    print(json.dumps(out) if args.json else table(out))
    return 0


def shift(args: argparse.Namespace) -> int:
    if args.url:
        print("meco bench shift starts an empty embedded service per setting; drop --url", file=sys.stderr)
        return 2

    def service(aging: int) -> contextlib.AbstractContextManager[MeCoClient]:
        args.data_dir = tempfile.mkdtemp(prefix="meco-shift-")
        return _service(args, {args.family: args.k}, lfu_aging_hits=aging)

    out = run_shift_bench(service, args.family or sorted(ALL)[0], [int(a) for a in args.aging.split(",")],
                          args.tasks, args.scenes, args.window)
    return _finish(args, "shift", out, plot_shift, format_shift)


def wait(args: argparse.Namespace) -> int:
    base = get_settings().model_copy(update={"standin_seed": args.seed})
    out = run_wait_bench(base, args.family or sorted(ALL)[0], args.scene_seed, args.repeat)
    print(json.dumps(out) if args.json else format_wait(out))
    return 0


def stats(args: argparse.Namespace) -> int:
    out = run_stats_bench(get_settings(), [int(n) for n in args.jobs.split(",")], sorted(ALL), args.repeat)
    print(json.dumps(out) if args.json else format_stats(out))
    return 0


def classes(args: argparse.Namespace) -> int:
    families = args.families.split(",") if args.families else sorted(ALL)
    out = run_classes_bench(families, args.samples, PAPER["scenario_classes"]["families"],
                            progress=sys.stderr.isatty())
    print(json.dumps(out) if args.json else format_classes(out))
    return 0


def meco_as(args: argparse.Namespace) -> dict[str, Any]:
    """The embedded service's settings for MeCo as the paper has it (no more references after an S-Planner
    failure, no LFU aging), unless --extensions asks for ours; the report says which (Info.extensions)."""
    return {} if getattr(args, "extensions", False) else {"more_references": 0, "lfu_aging_hits": 0}


def scaled(args: argparse.Namespace) -> argparse.Namespace:
    """--scale's values for the flags not given (a flag given wins)."""
    for name, value in SCALES[args.scale].items():
        if getattr(args, name) is None:
            setattr(args, name, value)
    return args


def _warm(flag: str, k: dict[str, int], families: list[str]) -> int | dict[str, int]:
    """--warm: one size for every family (at most the family's k: a cache table holds no more, and a family with
    fewer distinct scenes than that would be tried in vain), or "k", each family's k as the service has it."""
    if flag == "k":
        return {f: k[f] for f in families}
    n = int(flag)
    return {f: min(n, k[f]) for f in families} if any(k[f] < n for f in families) else n


def _log(args: argparse.Namespace, params: dict[str, Any]) -> RunLog | None:
    """The run's log: --out/run/results.jsonl (continued with --resume or read with --report-only), else one in
    memory; None after saying why the one under --out cannot be used."""
    if not args.out:
        if args.resume or getattr(args, "report_only", False):
            print("--resume and --report-only read the run kept under --out: give --out", file=sys.stderr)
            return None
        return RunLog()
    try:
        return RunLog(Path(args.out) / RUN_DIR / LOG_NAME, params,
                      resume=args.resume or getattr(args, "report_only", False))
    except RunLogError as e:
        print(f"meco bench: {e}", file=sys.stderr)
        return None


def _data_dir(args: argparse.Namespace, name: str) -> Path:
    """The embedded service `name`'s data dir: under --out/run/services, so that --resume reopens it with its
    cache and its jobs; a fresh temporary one without --out."""
    if not args.out:  # one scratch folder a run, so that a name is the same dir each time it is asked
        if getattr(args, "scratch", None) is None:
            args.scratch = tempfile.mkdtemp(prefix="meco-bench-")
        path = Path(args.scratch) / name
    else:
        path = Path(args.out) / RUN_DIR / "services" / name
    path.mkdir(parents=True, exist_ok=True)
    return path


def _unknown_protocol(args: argparse.Namespace, command: str) -> bool:
    """Says so on stderr if --protocol names none of PROTOCOLS."""
    if args.protocol in PROTOCOLS:
        return False
    print(f"{command}: unknown --protocol {args.protocol}; valid: {', '.join(PROTOCOLS)}", file=sys.stderr)
    return True


@contextlib.contextmanager
def _service(args: argparse.Namespace, cache_k: dict[str, int] | None, admin: bool = False,
             data_dir: Path | None = None, **settings_update: Any) -> Iterator[MeCoClient]:
    """A client of the service at --url, or of the embedded service in `data_dir` (or one kept for this run),
    with `settings_update` on top of the environment's settings; with its admin key if `admin`."""
    if args.url:
        if not args.key:
            raise SystemExit("--url needs --key (an API key of the service: meco keys create --role submit)")
        with MeCoClient(args.url, args.key) as client:
            yield client
        return
    if data_dir is None:
        data_dir = Path(getattr(args, "data_dir", None) or tempfile.mkdtemp(prefix="meco-bench-"))
    settings = get_settings().model_copy(update={
        "data_dir": data_dir, "database_url": "", "redis_url": "", "port": 0,
        "bootstrap_admin_key": False, "standin_seed": args.seed, **({"cache_k": cache_k} if cache_k else {}),
        **settings_update})
    with serve_embedded(settings) as svc, MeCoClient(svc.url, svc.admin_key if admin else svc.submit_key) as client:
        yield client
