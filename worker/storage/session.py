"""Connections to the stores: database engines and sessions, applying the Alembic migrations (the only way
tables are made), and the one Redis client factory."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import redis
from alembic import command
from alembic.config import Config
from pydantic_core import from_json
from sqlalchemy import Connection, Engine, Table, create_engine, event
from sqlalchemy.dialects import postgresql, sqlite
from sqlalchemy.orm import Session, sessionmaker

MIGRATIONS = Path(__file__).resolve().parents[2] / "migrations"
Upsert = sqlite.Insert | postgresql.Insert  # the two dialects' INSERT ... ON CONFLICT
INSERTS: dict[str, Callable[[Table], Upsert]] = {"sqlite": sqlite.insert, "postgresql": postgresql.insert}


def make_engine(url: str) -> Engine:
    """SQLite in WAL mode with a busy timeout, so the service and its worker processes share one file. JSON
    columns are decoded by pydantic-core's parser (the same values as the standard library's, about 5x faster
    on a plan's 300 kB of trajectory)."""
    if url.startswith("sqlite"):
        path = url.split("///", 1)[-1]
        if path and path != ":memory:":
            Path(path).parent.mkdir(parents=True, exist_ok=True)
        engine = create_engine(url, connect_args={"timeout": 30}, json_deserializer=from_json)

        @event.listens_for(engine, "connect")
        def _pragmas(conn, _record) -> None:  # noqa: ANN001
            cur = conn.cursor()
            cur.execute("PRAGMA journal_mode=WAL")
            cur.execute("PRAGMA busy_timeout=30000")
            cur.execute("PRAGMA foreign_keys=ON")
            cur.close()

        return engine
    return create_engine(url, pool_pre_ping=True, pool_size=5, max_overflow=5, json_deserializer=from_json)


def sessions(engine: Engine) -> sessionmaker[Session]:
    return sessionmaker(engine, expire_on_commit=False)


def migrate(url: str) -> None:
    """alembic upgrade head on `url`."""
    cfg = Config()
    cfg.set_main_option("script_location", str(MIGRATIONS))
    cfg.set_main_option("sqlalchemy.url", url.replace("%", "%%"))
    command.upgrade(cfg, "head")


def redis_client(url: str) -> redis.Redis | None:
    """The hot table's and the broker epoch's Redis, with timeouts so an outage is an error, not a hang."""
    if not url:
        return None
    return redis.Redis.from_url(url, socket_timeout=5, socket_connect_timeout=5, health_check_interval=15)


def upsert(conn: Connection, table: Table) -> Upsert:
    """An INSERT on `table` that takes ON CONFLICT clauses, in the dialect of `conn` (SQLite or PostgreSQL)."""
    return INSERTS[conn.dialect.name](table)
