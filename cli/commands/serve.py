"""`meco serve` and `meco keys`: the HTTP service and its API keys. Nothing here loads the twin or the engine."""

from __future__ import annotations

import argparse
import sys

import uvicorn

from service.app import create_app
from service.security import create_key
from worker.storage.session import make_engine, migrate, sessions
from worker.storage.settings import Settings, get_settings


def settings_of(args: argparse.Namespace) -> Settings:
    """The settings `meco serve` runs with (MECO_* variables), with --data-dir and --database-url over them: every
    command that opens the database opens the one the service does."""
    over = {k: v for k, v in (("data_dir", getattr(args, "data_dir", None)),
                              ("database_url", getattr(args, "database_url", None))) if v is not None}
    return get_settings().model_copy(update=over) if over else get_settings()


def serve(args: argparse.Namespace) -> int:
    settings = settings_of(args)
    uvicorn.run(create_app(settings), host=args.host or settings.host, port=args.port or settings.port,
                log_level=args.log_level)
    return 0


def migrate_database(args: argparse.Namespace) -> int:
    """The migrations alone: a deployment runs them once before the service and the workers start."""
    settings = settings_of(args)
    migrate(settings.sql_url)
    print(f"meco migrate: {settings.database_label} is at the head migration", file=sys.stderr)
    return 0


def keys_create(args: argparse.Namespace) -> int:
    settings = settings_of(args)
    migrate(settings.sql_url)
    try:
        key = create_key(sessions(make_engine(settings.sql_url)), args.role, args.tenant)
    except ValueError as e:
        raise SystemExit(f"meco keys create: {e}") from None
    print(f"meco keys create: a {args.role} key of tenant {args.tenant} in {settings.database_label} (a service on "
          "another database will refuse it)", file=sys.stderr)
    print(key)
    return 0
