"""How long the API takes to answer, for /metrics: a histogram of request durations by method, route template
and status, kept in the API process (one per app, so apps in one process do not share it)."""

from __future__ import annotations

import time

from prometheus_client import Histogram
from starlette.types import ASGIApp, Message, Receive, Scope, Send

# [s] from a cached answer (a few ms) to a task waited for (?wait, up to minutes)
BUCKETS = (0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0, 2.5, 5.0, 10.0, 30.0, 60.0, 120.0, 300.0)
UNMATCHED = "unmatched"  # a path no route has: one label, whatever was asked, so the series stay few


def request_durations() -> Histogram:
    """A histogram of no registry: /metrics registers it in the registry it builds for each scrape."""
    return Histogram("meco_http_request_duration_seconds", "time to answer an HTTP request, by route template",
                     labelnames=("method", "route", "status"), buckets=BUCKETS, registry=None)


class RequestTimer:
    """ASGI middleware: each HTTP request's time to its last byte, under its route's template (`/v1/tasks/{id}`,
    not the id), observed in `histogram`."""

    def __init__(self, app: ASGIApp, histogram: Histogram) -> None:
        self.app, self.histogram = app, histogram

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        start, status = time.perf_counter(), 500  # an app that raises before answering answers 500

        async def timed_send(message: Message) -> None:
            nonlocal status
            if message["type"] == "http.response.start":
                status = message["status"]
            await send(message)

        try:
            await self.app(scope, receive, timed_send)
        finally:
            route = getattr(scope.get("route"), "path", None) or UNMATCHED
            self.histogram.labels(scope["method"], route, str(status)).observe(time.perf_counter() - start)
