"""Fixtures of the service tests: a stand-in LLM that makes no mistakes (so outcomes are deterministic), and the
embedded service (SQLite, local worker processes) running in this process on a free port."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import httpx
import pytest

from clients.demo import start_embedded
from service.security import create_key
from tests.servers import free_port
from tests.service.procs import standin
from worker.db.session import make_engine, sessions
from worker.settings import Settings


@pytest.fixture(scope="session")
def standin_url():
    proc, url = standin(error_rate=0.0)
    yield url
    proc.stop()


@dataclass
class Service:
    url: str
    settings: Settings
    submit_key: str
    admin_key: str
    server: object = None  # the uvicorn server running the app in this process

    @property
    def runtime(self):  # noqa: ANN201 (service.runtime.Runtime)
        return self.server.config.app.state.runtime

    def client(self, key: str | None = None) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=120,
                            headers={"Authorization": f"Bearer {key or self.submit_key}"})


@contextmanager
def running_service(tmp_path, standin_url: str, **overrides) -> Iterator[Service]:  # noqa: ANN001
    """The embedded service on a fresh data dir, with a submit and an admin key."""
    settings = Settings(data_dir=tmp_path, llm_base_url=standin_url, llm_model="meco-standin", local_workers=1,
                        port=free_port(), bootstrap_admin_key=False, **overrides)
    url, server, thread = start_embedded(settings)
    try:
        sm = sessions(make_engine(settings.sql_url))
        yield Service(url, settings, create_key(sm, "submit"), create_key(sm, "admin"), server)
    finally:
        server.should_exit = True
        thread.join(30)


@pytest.fixture(scope="module")
def embedded(tmp_path_factory, standin_url):
    with running_service(tmp_path_factory.mktemp("embedded"), standin_url) as svc:
        yield svc
