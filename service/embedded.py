"""The embedded service (SQLite, local worker processes, the stand-in unless an LLM is configured) run in this
process on a free port, for the demo, a benchmark without --url, and the tests; clients reach it over HTTP."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import cast

import httpx
import uvicorn
from fastapi import FastAPI

from service.app import create_app
from service.runtime import Runtime
from service.security import create_key
from worker.process import free_port
from worker.storage.session import make_engine, sessions
from worker.storage.settings import Settings

READY_TIMEOUT_S = 120
# One service starts at a time in a process: startup runs Alembic's migrations, whose context is the process's
# (two services started side by side, as a bench's arms are, failed with KeyError 'config').
_STARTING = threading.Lock()


@dataclass
class Embedded:
    url: str
    settings: Settings
    submit_key: str
    admin_key: str
    server: uvicorn.Server

    @property
    def runtime(self) -> Runtime:
        app = cast(FastAPI, self.server.config.app)  # uvicorn types it as any ASGI app, or its import string
        return cast(Runtime, app.state.runtime)


@contextmanager
def serve_embedded(settings: Settings) -> Iterator[Embedded]:
    """Serve `settings` (port 0: a free one) until the block ends; yields the URL and two fresh keys."""
    if not settings.port:
        settings = settings.model_copy(update={"port": free_port()})
    server = uvicorn.Server(uvicorn.Config(create_app(settings), host=settings.host, port=settings.port,
                                           log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True, name="meco-embedded")
    url = f"http://{settings.host}:{settings.port}"
    try:
        with _STARTING:
            thread.start()
            _wait_ready(url, thread)
        sm = sessions(make_engine(settings.sql_url))
        yield Embedded(url, settings, create_key(sm, "submit"), create_key(sm, "admin"), server)
    finally:
        server.should_exit = True
        thread.join(60)


def _wait_ready(url: str, thread: threading.Thread) -> None:
    deadline = time.monotonic() + READY_TIMEOUT_S
    while time.monotonic() < deadline:
        if not thread.is_alive():
            raise RuntimeError(f"the embedded service at {url} stopped while starting")
        try:
            if httpx.get(f"{url}/readyz", timeout=2).status_code == 200:
                return
        except httpx.HTTPError:
            pass
        time.sleep(0.3)
    raise RuntimeError(f"the embedded service at {url} did not become ready within {READY_TIMEOUT_S} s")
