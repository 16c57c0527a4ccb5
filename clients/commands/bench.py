"""`meco bench` and `meco bench sweep`: MeCoBench against the service at --url or the embedded one."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from clients.alpha_bench import format_table as format_alpha
from clients.alpha_bench import plot as plot_alpha
from clients.alpha_bench import run_alpha_bench
from clients.bench import PROTOCOLS, format_table, run_bench
from clients.classes_bench import format_table as format_classes
from clients.classes_bench import run_classes_bench
from clients.embedded import serve_embedded
from clients.paper import PAPER, run_paper
from clients.paper import markdown as paper_markdown
from clients.physics_bench import format_table as format_physics
from clients.physics_bench import run_physics_bench
from clients.report import header, write
from clients.sdk import MeCoClient
from clients.search_bench import format_table as format_search
from clients.search_bench import run_search_bench
from clients.shift_bench import format_table as format_shift
from clients.shift_bench import plot as plot_shift
from clients.shift_bench import run_shift_bench
from clients.stats_bench import format_table as format_stats
from clients.stats_bench import run_stats_bench
from clients.sweep import markdown, run_sweep
from clients.sweep import write as write_sweep
from clients.wait_bench import format_table as format_wait
from clients.wait_bench import run_wait_bench
from sim.families import ALL
from worker.storage.settings import get_settings


def bench(args: argparse.Namespace) -> int:
    sub = {"sweep": sweep, "physics": physics, "search": search, "shift": shift, "wait": wait, "stats": stats,
           "paper": paper, "alpha": alpha, "classes": classes}
    if getattr(args, "bench_command", None) in sub:
        return sub[args.bench_command](args)
    ablations = tuple(a for a in (args.ablations or "").split(",") if a)

    if _unknown_protocol(args, "meco bench"):
        return 2
    deployed = args.protocol == "deployed"

    def own_cache() -> contextlib.AbstractContextManager[MeCoClient]:
        """An empty embedded service of its own (the ablation without selective caching warms it; the deployed
        protocol imports the warm cache into it, as an admin)."""
        args.data_dir = tempfile.mkdtemp(prefix="meco-bench-own-")
        return _service(args, None, admin=deployed, standin_latency=args.llm_latency, **meco_as(args))

    if any(a.startswith("no-selective") for a in ablations) and args.url:
        print("meco bench: the no-selective ablations need a cache of their own, so they run on the embedded "
              "service only; skipped with --url", file=sys.stderr)
    if deployed and args.url:
        print("meco bench: the deployed protocol runs each method on a copy of the warm cache of its own, so it "
              "runs on the embedded service only; drop --url", file=sys.stderr)
        return 2
    with _service(args, None, admin=deployed, standin_latency=args.llm_latency, **meco_as(args)) as client:
        info = client.info()
        meta = header(info, client.url)
        families = args.families.split(",") if args.families else sorted(info["k"])  # every family it serves
        run = run_bench(client, families, args.scenarios.split(","), args.tasks, args.warm, args.planner,
                        args.concurrency, ablations=ablations, own_cache=None if args.url else own_cache,
                        protocol=args.protocol)
    report = {"meta": meta, "planner": args.planner, "tasks_per_scenario": args.tasks, "warm_per_family": args.warm,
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
    def service(k: int) -> contextlib.AbstractContextManager[MeCoClient]:
        return _service(args, {args.family: k}, standin_latency=args.llm_latency)

    out = run_sweep(service, args.family, ks, args.tasks, args.scenario, args.planner, args.concurrency)
    if args.out:
        for path in write_sweep(Path(args.out), out):
            print(path, file=sys.stderr)
    print(json.dumps(out) if args.json else markdown(out))
    return 0


def paper(args: argparse.Namespace) -> int:
    if args.url:
        print("meco bench paper starts an embedded service per planner; drop --url", file=sys.stderr)
        return 2
    if _unknown_protocol(args, "meco bench paper"):
        return 2

    def service() -> contextlib.AbstractContextManager[MeCoClient]:
        args.data_dir = tempfile.mkdtemp(prefix="meco-paper-")
        return _service(args, None, admin=args.protocol == "deployed", standin_latency=args.llm_latency,
                        **meco_as(args))

    families = args.families.split(",") if args.families else sorted(ALL)
    t0 = time.monotonic()
    out = run_paper(service, families, args.tasks, args.warm, args.planners.split(","), args.concurrency,
                    protocol=args.protocol)
    with service() as client:
        meta = header(client.info(), client.url)
    out.update(meta=meta, wall_s=round(time.monotonic() - t0, 1))
    head = [f"- LLM backend: **{meta['llm_backend']}**", f"- machine: {meta['machine']['host']}, "
            f"{meta['machine']['cpus']} CPUs; date {meta['date']}; wall time {out['wall_s']} s",
            f"- {args.tasks} tasks per family and scenario, a warm cache of {args.warm}; planners "
            f"{args.planners}; protocol {args.protocol}; the paper: {PAPER['source']}"]
    text = paper_markdown(out, head)
    if args.out:
        Path(args.out).mkdir(parents=True, exist_ok=True)
        (Path(args.out) / "paper.json").write_text(json.dumps(out, indent=1))
        (Path(args.out) / "paper.md").write_text(text)
        print(Path(args.out) / "paper.md", file=sys.stderr)
    print(json.dumps(out) if args.json else text)
    return 0


def physics(args: argparse.Namespace) -> int:
    families = args.families.split(",") if args.families else sorted(ALL)
    out = run_physics_bench(families, args.tasks)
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
    out = run_classes_bench(families, args.samples, progress=sys.stderr.isatty())
    print(json.dumps(out) if args.json else format_classes(out))
    return 0


def meco_as(args: argparse.Namespace) -> dict[str, Any]:
    """The embedded service's settings for MeCo as the paper has it (no more references after an S-Planner
    failure, no LFU aging), unless --extensions asks for ours; the report says which (Info.extensions)."""
    return {} if getattr(args, "extensions", False) else {"more_references": 0, "lfu_aging_hits": 0}


def _unknown_protocol(args: argparse.Namespace, command: str) -> bool:
    """Says so on stderr if --protocol names none of PROTOCOLS."""
    if args.protocol in PROTOCOLS:
        return False
    print(f"{command}: unknown --protocol {args.protocol}; valid: {', '.join(PROTOCOLS)}", file=sys.stderr)
    return True


@contextlib.contextmanager
def _service(args: argparse.Namespace, cache_k: dict[str, int] | None, admin: bool = False,
             **settings_update: Any) -> Iterator[MeCoClient]:
    """A client of the service at --url, or of the embedded service in a data dir kept for this run (with
    `settings_update` on top of the environment's settings; with its admin key if `admin`)."""
    if args.url:
        if not args.key:
            raise SystemExit("--url needs --key (an API key of the service: meco keys create --role submit)")
        with MeCoClient(args.url, args.key) as client:
            yield client
        return
    if not getattr(args, "data_dir", None):
        args.data_dir = tempfile.mkdtemp(prefix="meco-bench-")
    settings = get_settings().model_copy(update={
        "data_dir": Path(args.data_dir), "database_url": "", "redis_url": "", "port": 0,
        "bootstrap_admin_key": False, "standin_seed": args.seed, **({"cache_k": cache_k} if cache_k else {}),
        **settings_update})
    with serve_embedded(settings) as svc, MeCoClient(svc.url, svc.admin_key if admin else svc.submit_key) as client:
        yield client
