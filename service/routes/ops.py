"""What operators and orchestrators poll: liveness, readiness (database, Redis, workers), Prometheus metrics."""

from __future__ import annotations

import itertools

from fastapi import APIRouter, Request, Response
from fastapi.responses import JSONResponse
from prometheus_client import CollectorRegistry, generate_latest
from prometheus_client.core import CounterMetricFamily, GaugeMetricFamily, HistogramMetricFamily
from prometheus_client.exposition import CONTENT_TYPE_LATEST
from sqlalchemy import text

from service.deps import OptionalCaller, RuntimeDep, reader
from service.families import families
from service.public import Health, Info
from service.security import Caller
from service.stats import Totals, entry_counts, job_counts, tenant_names, totals_of
from worker.storage import tallies

router = APIRouter(tags=["ops"])


@router.get("/healthz", response_model=Health)
def healthz() -> Health:
    """The process answers."""
    return Health(status="ok")


@router.get("/v1/info", response_model=Info)
def info(rt: RuntimeDep) -> Info:
    """The LLM backend, database and queue this service runs on (no secrets: hosts only)."""
    return Info(version=rt.version, llm_backend=rt.backend, database=rt.settings.database_label,
                queue=rt.settings.queue_label, k={f: rt.k_of(f) for f in sorted(families())},
                extensions={"more_references": rt.settings.more_references,
                            "lfu_aging_hits": rt.settings.lfu_aging_hits},
                knobs={f: facts.knobs for f, facts in sorted(families().items())})


@router.get("/readyz", response_model=Health, responses={503: {"model": Health}})
def readyz(rt: RuntimeDep) -> JSONResponse:
    """Ready when the database, Redis (if configured) and at least one worker answer."""
    checks: dict[str, str] = {}
    try:
        with rt.sessions() as s:
            s.execute(text("SELECT 1"))
        checks["database"] = "ok"
    except Exception as e:  # noqa: BLE001 (any failure means not ready; the reason goes to the caller)
        checks["database"] = f"unreachable: {type(e).__name__}"
    if rt.settings.redis_url:
        try:
            rt.dispatcher.redis.ping()  # type: ignore[attr-defined]
            checks["redis"] = "ok"
        except Exception as e:  # noqa: BLE001
            checks["redis"] = f"unreachable: {type(e).__name__}"
    checks["workers"] = "ok" if rt.dispatcher.workers_alive() else "none reachable"
    ok = all(v == "ok" for v in checks.values())
    return JSONResponse(Health(status="ok" if ok else "unavailable", checks=checks).model_dump(),
                        status_code=200 if ok else 503)


class _CacheCollector:
    """Reads the numbers from SQL at scrape time, so every worker's work is counted, not just this process's: the
    tallies the workers keep as jobs commit and the global table's size, O(tenants x families) rows whatever the
    jobs. Every series is labelled with its tenant; a key sees its own tenant's, an operator's every one."""

    def __init__(self, rt: RuntimeDep, caller: Caller) -> None:
        self.rt = rt
        self.caller = caller

    def collect(self):  # noqa: ANN201 (a generator of metric families)
        by_tenant = {}
        with self.rt.sessions() as s:
            names = tenant_names(s) if self.caller.scope is None else [self.caller.scope]
            for tenant in names:
                read = tallies.read(s.connection(), tenant)
                by_tenant[tenant] = read, entry_counts(s, self.rt.k_of, tenant), job_counts(s, read, tenant)
        labels = ["tenant", "family"]
        gauges = {n: GaugeMetricFamily(f"meco_cache_{n}", d, labels=labels) for n, d in (
            ("entries", "tasks in the cache table"), ("global_table", "tasks in the global table"),
            ("k", "size bound of the cache table"))}
        # hits and misses are meco_cache_requests_total{result}, tokens meco_llm_tokens_total{kind}: one series each
        counters = {n: CounterMetricFamily(f"meco_{n}", d, labels=labels) for n, d in (
            ("cache_global_hits", "misses credited to a similar entry further down the global table"),
            ("cache_near_misses", "misses whose search found a candidate that came close"),
            ("llm_calls", "LLM calls made by finished tasks"))}
        requests = CounterMetricFamily("meco_cache_requests", "finished tasks that searched the cache, by result",
                                       labels=[*labels, "result"])
        tokens = CounterMetricFamily("meco_llm_tokens", "LLM tokens of finished tasks", labels=[*labels, "kind"])
        planning = HistogramMetricFamily("meco_planning_seconds", "planning time of finished tasks by source",
                                         labels=[*labels, "source"])
        jobs = GaugeMetricFamily("meco_jobs", "jobs by status", labels=[*labels, "status"])
        for (tenant, (read, entries, statuses)), fam in itertools.product(by_tenant.items(), sorted(families())):
            at = [tenant, fam]
            (n_entries, _, in_table), k = entries.get(fam, (0, 0, 0)), self.rt.k_of(fam)
            t = totals_of(read[fam]) if fam in read else Totals()
            gauges["entries"].add_metric(at, in_table)
            gauges["global_table"].add_metric(at, n_entries)
            gauges["k"].add_metric(at, k)
            for n, v in (("cache_global_hits", t.global_hits), ("cache_near_misses", t.near_misses),
                         ("llm_calls", t.llm_calls)):
                counters[n].add_metric(at, v)
            requests.add_metric([*at, "hit"], t.hits)
            requests.add_metric([*at, "miss"], t.misses)
            requests.add_metric([*at, "failed_reuse"], t.failed_reuses)
            tokens.add_metric([*at, "prompt"], t.prompt_tokens)
            tokens.add_metric([*at, "completion"], t.completion_tokens)
            tally = read.get(fam, tallies.Tallies())
            for source in sorted(tally.buckets):
                planning.add_metric([*at, source], tally.cumulative(source), tally.sums.get(source, 0.0))
            for status, n in statuses.get(fam, {}).items():
                jobs.add_metric([*at, status], n)
        yield from gauges.values()
        yield from counters.values()
        yield from (requests, tokens, planning, jobs)


class _BuildCollector:
    """meco_build_info: 1, labelled with what this service is: its version and the LLM model it asks."""

    def __init__(self, rt: RuntimeDep) -> None:
        self.rt = rt

    def collect(self):  # noqa: ANN201 (a generator of metric families)
        info = GaugeMetricFamily("meco_build_info", "the running service: its version and LLM model",
                                 labels=["version", "llm_model"])
        info.add_metric([self.rt.version, self.rt.settings.llm_model], 1)
        yield info


@router.get("/metrics", response_class=Response, responses={200: {"content": {"text/plain": {}}}})
def metrics(request: Request, rt: RuntimeDep, caller: OptionalCaller) -> Response:
    """Prometheus text format. The cache's series are labelled by tenant: the key's tenant's (an operator key:
    every tenant's; no key: the default tenant's); the HTTP request durations and the build info are the
    process's."""
    registry = CollectorRegistry()
    registry.register(_CacheCollector(rt, reader(caller)))
    registry.register(_BuildCollector(rt))
    registry.register(request.app.state.http_durations)
    return Response(generate_latest(registry), media_type=CONTENT_TYPE_LATEST)
