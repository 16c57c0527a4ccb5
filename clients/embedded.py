"""The embedded service (SQLite, local worker processes, the stand-in unless an LLM is configured) run in this
process on a free port, for the demo, a benchmark without --url, and the tests."""

from __future__ import annotations

import shutil
import sqlite3
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, closing, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import httpx
import uvicorn

from clients.sdk import MeCoClient
from service.app import create_app
from service.security import create_key
from worker.process import free_port
from worker.storage.session import make_engine, sessions

READY_TIMEOUT_S = 120
# One service starts at a time in a process: startup runs Alembic's migrations, whose context is the process's
# (two services started side by side, as a bench's arms are, failed with KeyError 'config').
_STARTING = threading.Lock()


@dataclass
class Embedded:
    url: str
    settings: Any  # worker.storage.settings.Settings
    submit_key: str
    admin_key: str
    server: uvicorn.Server

    @property
    def runtime(self) -> Any:  # service.runtime.Runtime
        return self.server.config.app.state.runtime


@contextmanager
def serve_embedded(settings: Any) -> Iterator[Embedded]:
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


KEPT = ".kept"  # a service's kept store: a data dir beside the service's, never served
DB_NAME = "meco.db"  # the embedded service's SQLite file in its data dir (worker/storage/settings.py)


class KeptStores:
    """clients.bench.Stores of embedded services, each in its data dir `folder(name)`: the `source` service's
    database copied by SQLite's backup (consistent while the service runs), and services started from that copy
    (`serve(name, copy_of)`, whose data dir seeded() fills)."""

    def __init__(self, serve: Callable[[str, str], AbstractContextManager[MeCoClient]],
                 folder: Callable[[str], Path], source: str, prefix: str = "") -> None:
        self.serve, self.folder, self.source, self.prefix = serve, folder, source, prefix

    def keep(self) -> None:
        kept = self.folder(self.source + KEPT) / DB_NAME
        if kept.exists():  # kept before a stop: the copies already made are of it
            return
        part = kept.with_suffix(".part")
        with closing(sqlite3.connect(self.folder(self.source) / DB_NAME)) as src, closing(sqlite3.connect(part)) as dst:
            src.backup(dst)
        part.replace(kept)

    def start(self, name: str) -> AbstractContextManager[MeCoClient]:
        return self.serve(self.prefix + name, self.source)


def seeded(folder: Callable[[str], Path], name: str, copy_of: str | None) -> Path:
    """`name`'s data dir; one that holds no store yet starts from `copy_of`'s kept store, if given."""
    path = folder(name)
    if copy_of is not None and not (path / DB_NAME).exists():
        part = path / (DB_NAME + ".part")
        shutil.copyfile(folder(copy_of + KEPT) / DB_NAME, part)
        part.replace(path / DB_NAME)
    return path
