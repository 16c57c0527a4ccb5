"""The FastAPI application: routers, the runtime started and stopped with the app, stable operation ids."""

from __future__ import annotations

import math
from collections.abc import AsyncIterator
from contextlib import asynccontextmanager
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from fastapi.routing import APIRoute

from service.routes import cache, dashboard, ops, scenarios, tasks
from service.runtime import start
from worker.settings import Settings, get_settings


def _operation_id(route: APIRoute) -> str:
    return f"{route.tags[0]}-{route.name}" if route.tags else route.name


def _json_safe(v: Any) -> Any:
    """Validation errors echo the input; a NaN or infinity there must not turn the 422 into a 500."""
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json_safe(x) for x in v]
    return v


async def _invalid_request(_: Request, exc: RequestValidationError) -> JSONResponse:
    return JSONResponse({"detail": _json_safe(jsonable_encoder(exc.errors()))}, status_code=422)


def create_app(settings: Settings | None = None) -> FastAPI:
    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        app.state.runtime = start(settings or get_settings())
        try:
            yield
        finally:
            app.state.runtime.close()

    app = FastAPI(title="MeCo planning service", version="0.1.0", lifespan=lifespan,
                  description="Memoized multi-robot task planning: similar solved tasks are adapted without the LLM "
                              "and every plan is validated in a MuJoCo twin of the cell.",
                  generate_unique_id_function=_operation_id)
    app.add_exception_handler(RequestValidationError, _invalid_request)
    for r in (tasks.router, scenarios.router, cache.router, ops.router, dashboard.router):
        app.include_router(r)
    return app
