"""The `meco` command line. The parser names each command's module and function (cli/commands/), and only
the chosen one is imported, so `meco serve` loads no physics and `meco sim` no web server."""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path

from sim.errors import UnknownName
from sim.names import LLM_PLANNERS
from worker.standin.config import LATENCY_FIXED_S, LATENCY_MODES, LATENCY_PER_TOKEN_S


def database_options(parser: argparse.ArgumentParser) -> None:
    """Where a command's database is, as `meco serve` takes it (else MECO_DATA_DIR, MECO_DATABASE_URL)."""
    parser.add_argument("--data-dir", type=Path, default=None,
                        help="the embedded SQLite's folder (its meco.db); default MECO_DATA_DIR or ./var")
    parser.add_argument("--database-url", default=None, help="a SQLAlchemy URL instead (PostgreSQL)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="meco", description="MeCo planning service for multi-robot cells")
    sub = parser.add_subparsers(dest="command", required=True)
    sim = sub.add_parser("sim", help="the MuJoCo twin").add_subparsers(dest="sim_command", required=True)

    check = sim.add_parser("check", help="run each seed's expert plan through validation, planning and physics")
    check.add_argument("--family", required=True)
    check.add_argument("--seeds", default="0-9", help="e.g. 0-29 or 1,4,7-9")
    check.add_argument("--json", action="store_true")
    check.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    check.set_defaults(run="cli.commands.sim:check")

    rend = sim.add_parser("render", help="write a PNG of a seeded scene")
    rend.add_argument("--family", required=True)
    rend.add_argument("--seed", type=int, default=0)
    rend.add_argument("--out", default="scene.png")
    rend.add_argument("--after", action="store_true", help="render after running the expert plan")
    rend.add_argument("--camera", default="teaser")
    rend.add_argument("--width", type=int, default=960)
    rend.add_argument("--height", type=int, default=720)
    rend.set_defaults(run="cli.commands.sim:render")

    mbench = sub.add_parser("bench", help="MeCoBench against the service: MeCo beside plain LLM planning")
    mbench.add_argument("--url", default=None, help="a running service; without it the embedded one is started")
    mbench.add_argument("--key", default=os.environ.get("MECO_API_KEY"), help="API key (or MECO_API_KEY)")
    mbench.add_argument("--families", "--family", default=None,
                        help="commas (default: every family the service has registered)")
    mbench.add_argument("--scenarios", "--scenario", default="random,similar,dissimilar",
                        help="random, similar, dissimilar (or S1, S2, S3), near (an easier variant: a cached task "
                             "moved a little); commas")
    mbench.add_argument("--tasks", type=int, default=30, help="scenario tasks per family and scenario")
    mbench.add_argument("--warm", default="10", help="random tasks the LLM solves into the cache first, per family: "
                                                        "a number, or k (each family's k)")
    mbench.add_argument("--planner", default="central", choices=LLM_PLANNERS)
    mbench.add_argument("--fill", choices=["planner", "expert"], default="planner",  # clients.bench.FILLS
                        help="who plans the warm-up's tasks: the planner under test, or the family's expert (no LLM: "
                             "a cache an earlier deployment built)")
    mbench.add_argument("--concurrency", type=int, default=2, help="submissions in flight")
    mbench.add_argument("--seed", type=int, default=0, help="the embedded stand-in's seed")
    mbench.add_argument("--extensions", action="store_true",
                        help="run MeCo with our mechanisms beyond the paper (more references after an S-Planner "
                             "failure, the settings' LFU aging); default: the paper's MeCo (embedded service)")
    mbench.add_argument("--ablations", default="",
                        help="MeCo without one mechanism, beside full MeCo and plain: no-similarity, no-splanner, "
                             "no-continuous, no-selective (commas; the paper's Table 1 and appendix), "
                             "no-selective-identical (no-selective on a cache of copies of one task: appendix A.2), "
                             "or our own variants no-splanner-example, no-selective-fifo")
    mbench.add_argument("--protocol", default="read-only",
                        help="how test tasks meet the cache (clients/bench.py PROTOCOLS): read-only (every scenario "
                             "meets the same warm cache) or deployed (admission on, one task at a time in a fixed "
                             "order, each method on a copy of the warm cache of its own; embedded service)")
    mbench.add_argument("--llm-latency", choices=LATENCY_MODES, default="model",
                        help="the embedded stand-in's latency model: model (counted as LLM time, not waited), "
                             "sleep (really waited), off")
    mbench.add_argument("--out", default=None, help="write report.json, report.md and PNG figures here")
    mbench.add_argument("--resume", action="store_true", help="continue the run kept under --out where it stopped")
    mbench.add_argument("--report-only", action="store_true",
                        help="run nothing: the report of what the run kept under --out holds (a stopped run too)")
    mbench.add_argument("--json", action="store_true")
    mbench.set_defaults(run="cli.commands.bench:bench")
    bsub = mbench.add_subparsers(dest="bench_command")
    sweep = bsub.add_parser("sweep", help="MeCo against the cache's task count k (embedded service)")
    sweep.add_argument("--family", required=True)
    sweep.add_argument("--k", default="1,5,10,20,40", help="cache bounds, commas")
    sweep.add_argument("--tasks", type=int, default=10, help="scenario tasks per k")
    sweep.add_argument("--scenario", default="random", choices=["random", "similar", "dissimilar", "near"])
    sweep.add_argument("--planner", default="central", choices=LLM_PLANNERS)
    sweep.add_argument("--fill", choices=["planner", "expert"], default="planner",  # clients.bench.FILLS
                       help="who plans the warm-up's tasks: the planner under test or the family's expert")
    sweep.add_argument("--concurrency", type=int, default=2)
    sweep.add_argument("--seed", type=int, default=0)
    sweep.add_argument("--llm-latency", choices=LATENCY_MODES, default="model")
    sweep.add_argument("--out", default=None, help="write sweep.json, sweep.md and sweep.png here")
    sweep.add_argument("--json", action="store_true")
    sweep.set_defaults(run="cli.commands.bench:bench")
    pap = bsub.add_parser("paper", help="every family x S1-S3 x MeCo, plain and the ablations, per planner, beside "
                                         "the paper's published numbers")
    pap.add_argument("--families", "--family", default=None, help="commas (default: every registered family)")
    pap.add_argument("--scale", choices=["custom", "reduced", "full"], default="custom",
                     help="presets of --tasks, --planners, --warm, --protocol (clients/paper.py SCALES): reduced 10 "
                          "tasks, roco and central, a cache of 10; full (the paper's) 30 tasks, four planners, "
                          "caches at k; custom 30 tasks, roco, a cache of 10. A flag given wins")
    pap.add_argument("--tasks", type=int, default=None, help="tasks per family and scenario (the paper: 30)")
    pap.add_argument("--extensions", action="store_true",
                        help="run MeCo with our mechanisms beyond the paper (more references after an S-Planner "
                             "failure, the settings' LFU aging); default: the paper's MeCo (embedded service)")
    pap.add_argument("--warm", default=None, help="warm cache per family: a number, or k (each family's k)")
    pap.add_argument("--planners", default=None, help="commas: central, roco, hmas2, react (Table 1 used roco)")
    pap.add_argument("--fill", choices=["planner", "expert"], default=None,  # clients.bench.FILLS
                     help="who plans the warm-up's tasks: planner (the one under test) or expert (no LLM: a cache an "
                          "earlier deployment built; the full scale's, shared by the planners)")
    pap.add_argument("--concurrency", type=int, default=2)
    pap.add_argument("--seed", type=int, default=0)
    pap.add_argument("--llm-latency", choices=LATENCY_MODES, default="model")
    pap.add_argument("--protocol", default=None, help="deployed or read-only, as for meco bench")
    pap.add_argument("--out", default=None, help="write paper.json and paper.md here; the run's results.jsonl and "
                                                  "its services' data dirs are kept here as it goes")
    pap.add_argument("--resume", action="store_true", help="continue the run kept under --out where it stopped")
    pap.add_argument("--report-only", action="store_true",
                     help="run nothing: the report of what the run kept under --out holds (a stopped run too)")
    pap.add_argument("--json", action="store_true")
    pap.set_defaults(run="cli.commands.bench:bench")
    phys = bsub.add_parser("physics", help="physics time of similar tasks: constant beside time-optimal timing")
    phys.add_argument("--families", "--family", default=None, help="commas (default: every registered family)")
    phys.add_argument("--tasks", type=int, default=6, help="similar tasks per family and timing")
    phys.add_argument("--json", action="store_true")
    phys.set_defaults(run="cli.commands.bench:bench")
    srch = bsub.add_parser("search", help="search time of hits and misses as the global table grows")
    srch.add_argument("--families", "--family", default=None, help="commas (default: every registered family)")
    srch.add_argument("--entries", default="10,100,1000", help="global-table sizes, commas")
    srch.add_argument("--queries", type=int, default=10, help="hit and miss tasks per size")
    srch.add_argument("--solved", type=int, default=200, help="scenes the expert solves per family (once, kept under "
                                                              "the data dir); larger tables are padded with distinct "
                                                              "scenes made of them")
    srch.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                      help="processes solving the scenes that fill the table (once; kept under the data dir)")
    srch.add_argument("--json", action="store_true")
    srch.set_defaults(run="cli.commands.bench:bench")
    alpha = bsub.add_parser("alpha", help="S-Planner success by a subtask's alpha_i, reuse forced (paper, Figure 2)")
    alpha.add_argument("--family", required=True, help="a family, best one of high overlap (the paper: Pack, Rope)")
    alpha.add_argument("--pairs", type=int, default=100, help="reference and fresh scene pairs")
    alpha.add_argument("--references", type=int, default=30, help="expert-solved reference scenes (kept under the "
                                                                   "data dir, shared with bench search)")
    alpha.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    alpha.add_argument("--out", default=None, help="a folder for alpha.json and alpha.png")
    alpha.add_argument("--json", action="store_true")
    alpha.set_defaults(run="cli.commands.bench:bench")
    shift = bsub.add_parser("shift", help="hit rate when the task distribution shifts, plain LFU beside aging")
    shift.add_argument("--family", default=None, help="default: the first registered family")
    shift.add_argument("--k", type=int, default=3, help="the cache table's bound for the run")
    shift.add_argument("--aging", default="0,4", help="MECO_LFU_AGING_HITS values, commas (0: plain LFU)")
    shift.add_argument("--tasks", type=int, default=24, help="tasks per phase")
    shift.add_argument("--scenes", type=int, default=3, help="scenes per phase")
    shift.add_argument("--window", type=int, default=4, help="tasks per hit-rate window")
    shift.add_argument("--seed", type=int, default=0, help="the embedded stand-in's seed")
    shift.add_argument("--url", default=None)
    shift.add_argument("--key", default=None)
    shift.add_argument("--out", default=None, help="a folder for shift.json and shift.png")
    shift.add_argument("--json", action="store_true")
    shift.set_defaults(run="cli.commands.bench:bench")
    wait = bsub.add_parser("wait", help="?wait round trip of an identical task: end notice beside 0.2 s polling")
    wait.add_argument("--family", default=None, help="default: the first registered family")
    wait.add_argument("--scene-seed", type=int, default=5, help="the first seed tried for the task to repeat")
    wait.add_argument("--repeat", type=int, default=40, help="identical tasks per mode")
    wait.add_argument("--seed", type=int, default=0, help="the embedded stand-in's seed")
    wait.add_argument("--json", action="store_true")
    wait.set_defaults(run="cli.commands.bench:bench")
    cls = bsub.add_parser("classes", help="tasks a family's sampler makes that similarity tells apart (Pi classes)")
    cls.add_argument("--families", "--family", default=None, help="commas (default: every registered family)")
    cls.add_argument("--samples", type=int, default=20000, help="sampler seeds drawn per family")
    cls.add_argument("--json", action="store_true")
    cls.set_defaults(run="cli.commands.bench:bench")
    stats = bsub.add_parser("stats", help="GET /v1/cache/stats with few and with many finished jobs")
    stats.add_argument("--jobs", default="100,100000", help="finished jobs in the database, commas")
    stats.add_argument("--repeat", type=int, default=50, help="calls per size")
    stats.add_argument("--json", action="store_true")
    stats.set_defaults(run="cli.commands.bench:bench")

    val = sim.add_parser("validate", help="check a plan exactly as it is on a scene (exit 1 if it may not run)")
    val.add_argument("plan", help="a task as GET /v1/tasks/{id} returns it, or a plan {\"steps\": [...]}")
    val.add_argument("--family", default=None, help="needed for a bare plan")
    val.add_argument("--scene", default=None, help="a TaskSpec JSON (family, objects); default: the task's own")
    val.add_argument("--seed", type=int, default=None, help="the family's seeded scene instead")
    val.add_argument("--json", action="store_true")
    val.set_defaults(run="cli.commands.sim:validate")

    bench = sim.add_parser("bench", help="medians of the twin's hot paths")
    bench.add_argument("--repeat", type=int, default=200, help="samples per micro-benchmark")
    bench.add_argument("--tasks", type=int, default=3, help="whole tasks per family")
    bench.add_argument("--json", action="store_true")
    bench.set_defaults(run="cli.commands.sim:bench")

    standin = sub.add_parser("standin-llm", help="the offline LLM stand-in (OpenAI chat-completions protocol)")
    standin.add_argument("--port", type=int, required=True)
    standin.add_argument("--host", default="127.0.0.1")
    standin.add_argument("--seed", type=int, default=0, help="replies depend only on the seed and the prompt")
    standin.add_argument("--error-rate", type=float, default=None, help="chance of a mistake (default: per family)")
    standin.add_argument("--fix-rate", type=float, default=None,
                         help="chance of fixing a mistake from feedback (default: per family)")
    standin.add_argument("--latency", choices=LATENCY_MODES, default="off",
                         help="model: report a DeepSeek-like latency per call in usage; sleep: wait it")
    standin.add_argument("--latency-fixed-s", type=float, default=LATENCY_FIXED_S)
    standin.add_argument("--latency-per-token-s", type=float, default=LATENCY_PER_TOKEN_S)
    standin.set_defaults(run="cli.commands.standin:standin_llm")

    sta = sub.add_parser("standin", help="the stand-in's calibration").add_subparsers(dest="standin_command",
                                                                                    required=True)
    cal = sta.add_parser("calibrate", help="plain planning from fresh scenes per family against the paper's number "
                                           "for the planner (a progress bar; prints the README's table)")
    cal.add_argument("--planner", default="roco", help="roco (Table 1's planner), central, hmas2 or react")
    cal.add_argument("--families", default=None, help="commas; default: every family")
    cal.add_argument("--seeds", type=int, default=30, help="fresh scenes per family, seeds 0 to N - 1")
    cal.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    cal.add_argument("--json", action="store_true")
    cal.set_defaults(run="cli.commands.standin:calibrate")

    serve = sub.add_parser("serve", help="the HTTP service (settings: MECO_* variables, see the README)")
    serve.add_argument("--host", default=None)
    serve.add_argument("--port", type=int, default=None)
    serve.add_argument("--log-level", default="info")
    database_options(serve)
    serve.set_defaults(run="cli.commands.serve:serve")

    work = sub.add_parser("worker", help="a Celery worker (needs MECO_REDIS_URL)")
    work.add_argument("--concurrency", type=int, default=min(2, os.cpu_count() or 1))
    work.add_argument("--name", default=None, help="Celery node name, e.g. w1@%%h")
    work.add_argument("--log-level", default="info")
    work.set_defaults(run="cli.commands.worker:worker")

    mig = sub.add_parser("migrate", help="bring the database's schema to this version (meco serve does it too)")
    database_options(mig)
    mig.set_defaults(run="cli.commands.serve:migrate_database")

    keys = sub.add_parser("keys", help="API keys").add_subparsers(dest="keys_command", required=True)
    kc = keys.add_parser("create", help="make a key and print it (it is stored hashed and shown only once)")
    kc.add_argument("--role", required=True, choices=["viewer", "submit", "admin", "operator"],
                    help="viewer reads, submit plans, admin also manages the tenant's cache, operator is an admin "
                         "who reads every tenant")
    kc.add_argument("--tenant", default="default", help="whose key it is: a tenant's tasks, cache and stats are "
                                                        "its own (default: %(default)s, the embedded one)")
    database_options(kc)
    kc.set_defaults(run="cli.commands.serve:keys_create")

    cache = sub.add_parser("cache", help="move a cache between services (an admin key)").add_subparsers(
        dest="cache_command", required=True)
    for name, what in (("export", "write a family's entries to a file"),
                       ("import", "add a file's entries, each re-validated in the service's twin"),
                       ("revalidate", "check stale entries (validated by another twin) again, keep those that pass")):
        cmd = cache.add_parser(name, help=what)
        cmd.add_argument("--url", default=os.environ.get("MECO_URL", "http://127.0.0.1:8000"),
                         help="the service (or MECO_URL)")
        cmd.add_argument("--key", default=os.environ.get("MECO_API_KEY"), help="an admin key (or MECO_API_KEY)")
    cache.choices["export"].add_argument("--family", required=True)
    cache.choices["export"].add_argument("--out", type=Path, required=True)
    cache.choices["export"].set_defaults(run="cli.commands.cache:export")
    cache.choices["import"].add_argument("file", type=Path)
    cache.choices["import"].add_argument("--quiet", action="store_true", help="no progress bar")
    cache.choices["import"].set_defaults(run="cli.commands.cache:import_")
    cache.choices["revalidate"].add_argument("--family", default=None, help="default: every family")
    cache.choices["revalidate"].add_argument("--quiet", action="store_true", help="no progress bar")
    cache.choices["revalidate"].set_defaults(run="cli.commands.cache:revalidate")

    demo = sub.add_parser("demo", help="start the embedded service and send it a short run of tasks")
    demo.add_argument("--family", default=None, help="commas (default: every family the service has registered)")
    demo.add_argument("--seed", type=int, default=0)
    demo.set_defaults(run="cli.commands.demo:demo")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    module, _, function = args.run.partition(":")
    try:
        return getattr(importlib.import_module(module), function)(args)
    except UnknownName as e:  # a family, robot or agent the user named that does not exist
        print(f"meco: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
