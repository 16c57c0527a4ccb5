"""The embedded service (SQLite, local worker processes) for the API tests, one per test module."""

from __future__ import annotations

import pytest

from tests.embedded import running_service


@pytest.fixture(scope="module")
def embedded(tmp_path_factory, standin_url):
    with running_service(tmp_path_factory.mktemp("embedded"), standin_url) as svc:
        yield svc
