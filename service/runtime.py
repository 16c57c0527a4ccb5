"""What the service process holds while it runs: settings, database, store, dispatcher, sweeper, the
stand-in LLM when it started one, and one twin per family for generating scenarios."""

from __future__ import annotations

import logging
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass, field

from sqlalchemy.orm import Session, sessionmaker

from service.security import create_key, key_count
from sim.runner import Cell
from worker.db.session import make_engine, migrate, sessions
from worker.dispatch import Dispatcher, Sweeper, make_dispatcher
from worker.jobs import k_of, redis_client
from worker.settings import Settings
from worker.sqlstore import SqlStore
from worker.standin.server import MODEL as STANDIN_MODEL

log = logging.getLogger("meco.service")


@dataclass
class Runtime:
    settings: Settings
    sessions: sessionmaker[Session]
    store: SqlStore
    dispatcher: Dispatcher
    sweeper: Sweeper
    k_of: Callable[[str], int]
    backend: str
    stops: list[Callable[[], None]] = field(default_factory=list)
    version: str = field(default_factory=lambda: _version())
    cells: dict[str, Cell] = field(default_factory=dict)
    cell_lock: threading.Lock = field(default_factory=threading.Lock)

    def close(self) -> None:
        self.sweeper.stopped.set()
        self.dispatcher.close()
        for stop in reversed(self.stops):
            stop()


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("meco")
    except PackageNotFoundError:
        return "unknown"


def say(text: str) -> None:
    """Start-up messages a person must see (the first key, the stand-in), whatever the logging set-up."""
    print(f"meco: {text}", file=sys.stderr, flush=True)


def start(settings: Settings) -> Runtime:
    """Migrate, make the first key, start the stand-in (embedded mode without an LLM), the dispatcher, the sweeper."""
    migrate(settings.sql_url)
    sm = sessions(make_engine(settings.sql_url))
    if settings.bootstrap_admin_key and key_count(sm) == 0:
        say(f"first start: created an admin API key (shown once): {create_key(sm, 'admin')}")
    stops: list[Callable[[], None]] = []
    backend = (f"{settings.llm_model} at {settings.llm_base_url}" if settings.llm_base_url
               else "each worker's own offline stand-in (MECO_LLM_BASE_URL unset)")
    if settings.llm_model == STANDIN_MODEL:
        backend = f"offline stand-in ({STANDIN_MODEL}) at {settings.llm_base_url}"
    if not settings.redis_url and not settings.llm_base_url:
        from worker.standin.server import start_in_thread

        url, stop = start_in_thread(seed=settings.standin_seed, quiet=True)
        stops.append(stop)
        settings = settings.model_copy(update={"llm_base_url": url, "llm_model": STANDIN_MODEL})
        backend = f"offline stand-in at {url} (seed {settings.standin_seed}, default error model, DeepSeek tokenizer)"
        say(f"no LLM endpoint configured (MECO_LLM_BASE_URL): started the offline stand-in at {url}")
    kf = k_of(settings)
    store = SqlStore(sm, kf, redis_client(settings))
    dispatcher = make_dispatcher(settings)
    sweeper = Sweeper(sm, dispatcher, settings.sweep_interval_s)
    sweeper.start()
    say(f"database {settings.database_label}; jobs: {settings.queue_label}; LLM: {backend}")
    return Runtime(settings, sm, store, dispatcher, sweeper, kf, backend, stops)
