"""The embedded service for tests: a fresh data dir, the stand-in at `standin_url`, a submit and an admin key."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import httpx

from service.embedded import Embedded, serve_embedded
from worker.storage.settings import Settings


class Service(Embedded):
    def client(self, key: str | None = None) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=120,
                            headers={"Authorization": f"Bearer {key or self.submit_key}"})


@contextmanager
def running_service(tmp_path, standin_url: str, **overrides) -> Iterator[Service]:  # noqa: ANN001
    """The embedded service on a fresh data dir, with a submit and an admin key."""
    options = {"data_dir": tmp_path, "llm_base_url": standin_url, "llm_model": "meco-standin", "local_workers": 1,
               "port": 0, "bootstrap_admin_key": False, **overrides}
    settings = Settings(**options)
    with serve_embedded(settings) as svc:
        yield Service(**vars(svc))
