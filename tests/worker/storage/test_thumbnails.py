"""Entry pictures asked for once (SQLite and a real PostgreSQL): a second ask while one is coming asks nothing,
a stale ask is made again, and a stored picture is what is served."""

from __future__ import annotations

import pytest

from devtools.servers import PostgresServer
from worker.storage import thumbnails
from worker.storage.session import make_engine, migrate


@pytest.fixture(scope="module")
def postgres():
    with PostgresServer() as pg:
        yield pg


@pytest.fixture(params=["sqlite", "postgresql"])
def engine(request, tmp_path):  # noqa: ANN001
    url = f"sqlite:///{tmp_path / 'meco.db'}" if request.param == "sqlite" else request.getfixturevalue(
        "postgres").fresh_database_url()
    migrate(url)
    return make_engine(url)


def test_a_picture_is_asked_for_once_until_it_goes_stale(engine) -> None:  # noqa: ANN001
    with engine.begin() as conn:
        assert thumbnails.wanted(conn, ["e1", "e2"], now=1000.0) == ["e1", "e2"]
        assert thumbnails.wanted(conn, ["e1", "e2"], now=1001.0) == []
        thumbnails.save(conn, "e2", b"\x89PNG picture")
        assert thumbnails.rendered(conn, ["e1", "e2"]) == {"e2"}
        later = 1000.0 + thumbnails.RETRY_S + 1
        assert thumbnails.wanted(conn, ["e1", "e2"], now=later) == ["e1"]  # e2 is drawn; e1's ask went stale
        assert thumbnails.png_of(conn, "e2") == b"\x89PNG picture" and thumbnails.png_of(conn, "e1") is None
