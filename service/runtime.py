"""What the service process holds while it runs: settings, database, store, dispatcher, sweeper, and the
stand-in LLM process when it started one. It loads no physics: whatever needs the twin is a job."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version

import httpx
from sqlalchemy.orm import Session, sessionmaker

from service.families import families
from service.security import create_key, key_count
from worker.jobs.dispatch import Dispatcher, make_dispatcher
from worker.jobs.notify import RedisListener
from worker.jobs.sweeper import Sweeper
from worker.process import free_port
from worker.standin.config import MODEL as STANDIN_MODEL
from worker.standin.config import latency_model
from worker.storage.session import make_engine, migrate, redis_client, sessions
from worker.storage.settings import Settings
from worker.storage.sqlstore import SqlStore

log = logging.getLogger("meco.service")
STANDIN_READY_S = 120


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
    version: str = field(default_factory=lambda: package_version())

    def close(self) -> None:
        self.sweeper.stopped.set()
        self.dispatcher.close()
        for stop in reversed(self.stops):
            stop()


def package_version() -> str:
    """The installed package's version (pyproject.toml), the one /v1/info, /openapi.json and /metrics give."""
    try:
        return version("meco")
    except PackageNotFoundError:
        return "unknown"


def say(text: str) -> None:
    """Start-up messages a person must see (the first key, the stand-in), whatever the logging set-up."""
    print(f"meco: {text}", file=sys.stderr, flush=True)


def start_standin(seed: int, latency: str = "off") -> tuple[str, Callable[[], None]]:
    """The offline stand-in as a child process (it exits with this one): its base URL and a stop."""
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "worker.standin", "--port", str(port), "--seed", str(seed),
                             "--latency", latency, "--quiet", "--parent", str(os.getpid())])
    url = f"http://127.0.0.1:{port}/v1"
    deadline = time.monotonic() + STANDIN_READY_S
    while True:
        if proc.poll() is not None:
            raise RuntimeError(f"the offline stand-in exited with {proc.returncode} while starting")
        try:
            httpx.get(f"{url}/models", timeout=2)
            break
        except httpx.HTTPError:
            if time.monotonic() > deadline:
                proc.kill()
                raise RuntimeError(f"the offline stand-in did not answer within {STANDIN_READY_S} s") from None
            time.sleep(0.2)

    def stop() -> None:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()

    return url, stop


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
        url, stop = start_standin(settings.standin_seed, settings.standin_latency)
        stops.append(stop)
        settings = settings.model_copy(update={"llm_base_url": url, "llm_model": STANDIN_MODEL})
        backend = (f"offline stand-in at {url} (seed {settings.standin_seed}, error model calibrated per family "
                   f"against the paper's 'without S-Planner' success rates, DeepSeek tokenizer, "
                   f"{latency_model(settings.standin_latency)})")
        say(f"no LLM endpoint configured (MECO_LLM_BASE_URL): started the offline stand-in at {url}")
    facts = families()

    def k_of(family: str) -> int:
        return settings.k(family, facts[family].k)

    store = SqlStore(sm, k_of, redis_client(settings.redis_url))
    dispatcher = make_dispatcher(settings)
    if settings.redis_url and settings.wait_notify:
        listener = RedisListener(settings.redis_url, dispatcher.notices)
        listener.start()
        stops.append(listener.stop)
    sweeper = Sweeper(sm, dispatcher, settings.sweep_interval_s)
    sweeper.start()
    say(f"database {settings.database_label}; jobs: {settings.queue_label}; LLM: {backend}")
    return Runtime(settings, sm, store, dispatcher, sweeper, k_of, backend, stops)
