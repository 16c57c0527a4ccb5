"""The FastAPI application: routers, the runtime started and stopped with the app, stable operation ids, and the
request guard and error bodies that keep every bad request a small 4xx."""

from __future__ import annotations

from collections.abc import AsyncIterator
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.exceptions import RequestValidationError
from fastapi.routing import APIRoute

from service.docs import serve_docs
from service.errors import invalid_request
from service.guard import BodyGuard
from service.httpmetrics import RequestTimer, request_durations
from service.routes import cache, dashboard, ops, plans, scenarios, tasks
from service.runtime import package_version, start
from worker.storage.settings import Settings, get_settings


def _operation_id(route: APIRoute) -> str:
    return f"{route.tags[0]}-{route.name}" if route.tags else route.name


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        app.state.runtime = start(settings)
        try:
            yield
        finally:
            app.state.runtime.close()

    app = FastAPI(title="MeCo planning service", version=package_version(), lifespan=lifespan,
                  description="Memoized multi-robot task planning: similar solved tasks are adapted without the LLM "
                              "and every plan is validated in a MuJoCo twin of the cell.",
                  generate_unique_id_function=_operation_id, docs_url=None, redoc_url=None,  # service/docs.py
                  redirect_slashes=False)  # /v1/tasks/ names no task: a 404, not a redirect to another route
    app.add_exception_handler(
        RequestValidationError, invalid_request)  # type: ignore[arg-type]  # Starlette types handlers for any Exception
    app.add_middleware(BodyGuard, limit=settings.max_body_bytes)
    app.state.http_durations = request_durations()  # read by /metrics
    app.add_middleware(RequestTimer, histogram=app.state.http_durations)  # outermost: a refused body is timed too
    for r in (tasks.router, plans.router, scenarios.router, cache.router, ops.router, dashboard.router):
        app.include_router(r)
    serve_docs(app)
    return app
