"""The real-server helpers of devtools/servers.py work: Redis, PostgreSQL and headless Chromium."""

from __future__ import annotations

import functools
import socket
import threading
from collections.abc import Iterator
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest
import redis
import sqlalchemy as sa

from devtools.servers import PostgresServer, RedisServer, chromium_dump_dom, chromium_screenshot, free_port

PAGE = """<!doctype html>
<html><head><title>meco check</title></head>
<body>
  <h1>dashboard check</h1>
  <div id="answer">pending</div>
  <script>document.getElementById("answer").textContent = "js:" + (6 * 7);</script>
</body></html>
"""


def test_free_port_is_bindable() -> None:
    port = free_port()
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as sock:
        sock.bind(("127.0.0.1", port))  # raises if another socket holds it
        sock.listen()
        assert sock.getsockname()[1] == port


def test_redis_restart_empty_keeps_url() -> None:
    with RedisServer() as server:
        url = server.url
        assert url == f"redis://127.0.0.1:{server.port}/0"
        with redis.Redis.from_url(url) as client:
            client.set("meco:key", "value")
            assert client.get("meco:key") == b"value"

        server.restart(empty=False)  # a snapshot survives a graceful restart...
        with redis.Redis.from_url(url) as client:
            assert client.get("meco:key") == b"value"

        server.restart(empty=True)  # ...and an empty restart loses everything
        assert server.url == url
        with redis.Redis.from_url(url) as client:
            assert client.ping()
            assert client.get("meco:key") is None
            assert client.dbsize() == 0
        tmpdir = server.tmpdir
    assert tmpdir is not None and not tmpdir.exists()
    server.stop()  # a second stop is harmless


def test_postgres_create_insert_select() -> None:
    with PostgresServer() as server:
        assert server.url == f"postgresql+psycopg://meco:meco@127.0.0.1:{server.port}/meco"
        engine = sa.create_engine(server.url)
        try:
            with engine.begin() as conn:
                assert conn.execute(sa.text("SELECT current_user, current_database()")).one() == ("meco", "meco")
                conn.execute(sa.text("CREATE TABLE plans (id serial PRIMARY KEY, name text NOT NULL)"))
                conn.execute(sa.text("INSERT INTO plans (name) VALUES (:a), (:b)"), {"a": "sort", "b": "stack"})
            with engine.connect() as conn:
                rows = conn.execute(sa.text("SELECT id, name FROM plans ORDER BY id")).all()
            assert [tuple(r) for r in rows] == [(1, "sort"), (2, "stack")]
        finally:
            engine.dispose()
        tmpdir = server.tmpdir
    assert tmpdir is not None and not tmpdir.exists()
    server.stop()


@pytest.fixture
def page_url(tmp_path: Path) -> Iterator[str]:
    """A tiny page with a script, served by http.server in a thread."""
    (tmp_path / "index.html").write_text(PAGE)

    class QuietHandler(SimpleHTTPRequestHandler):
        def log_message(self, format: str, *args: object) -> None:
            pass

    httpd = ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(QuietHandler, directory=str(tmp_path)))
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}/index.html"
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=5)


def test_chromium_runs_javascript_and_screenshots(page_url: str, tmp_path: Path) -> None:
    dom = chromium_dump_dom(page_url)
    assert "dashboard check" in dom
    assert '<div id="answer">js:42</div>' in dom  # the script ran
    assert "pending" not in dom

    png = tmp_path / "shot.png"
    chromium_screenshot(page_url, str(png), size=(800, 600))
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(data[16:20], "big") == 800  # IHDR width
