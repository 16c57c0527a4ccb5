"""`meco serve` and `meco keys`: the HTTP service and its API keys. Nothing here loads the twin or the engine."""

from __future__ import annotations

import argparse

import uvicorn

from service.app import create_app
from service.security import create_key
from worker.storage.session import make_engine, migrate, sessions
from worker.storage.settings import get_settings


def serve(args: argparse.Namespace) -> int:
    settings = get_settings()
    uvicorn.run(create_app(settings), host=args.host or settings.host, port=args.port or settings.port,
                log_level=args.log_level)
    return 0


def keys_create(args: argparse.Namespace) -> int:
    url = get_settings().sql_url
    migrate(url)
    try:
        print(create_key(sessions(make_engine(url)), args.role, args.tenant))
    except ValueError as e:
        raise SystemExit(f"meco keys create: {e}") from None
    return 0
