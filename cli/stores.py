"""The data dirs of a benchmark's embedded services: a warm service's store kept beside it, and services started
from a copy of it (clients.bench.Stores), so every arm of a run meets one cache."""

from __future__ import annotations

import shutil
import sqlite3
from collections.abc import Callable
from contextlib import AbstractContextManager, closing
from pathlib import Path

from clients.sdk import MeCoClient
from worker.storage.settings import DB_NAME

KEPT = ".kept"  # a service's kept store: a data dir beside the service's, never served


class KeptStores:
    """clients.bench.Stores of embedded services, each in its data dir `folder(name)`: the `source` service's
    database copied by SQLite's backup (consistent while the service runs), and services started from that copy
    (`serve(name, copy_of)`, whose data dir seeded() fills)."""

    def __init__(self, serve: Callable[[str, str], AbstractContextManager[MeCoClient]],
                 folder: Callable[[str], Path], source: str, prefix: str = "") -> None:
        self.serve, self.folder, self.source, self.prefix = serve, folder, source, prefix

    def keep(self) -> None:
        kept = self.folder(self.source + KEPT) / DB_NAME
        if kept.exists():  # kept before a stop: the copies already made are of it
            return
        part = kept.with_suffix(".part")
        with closing(sqlite3.connect(self.folder(self.source) / DB_NAME)) as src, closing(sqlite3.connect(part)) as dst:
            src.backup(dst)
        part.replace(kept)

    def kept_here(self) -> bool:
        return (self.folder(self.source + KEPT) / DB_NAME).exists()

    def start(self, name: str) -> AbstractContextManager[MeCoClient]:
        return self.serve(self.prefix + name, self.source)


def seeded(folder: Callable[[str], Path], name: str, copy_of: str | None) -> Path:
    """`name`'s data dir; one that holds no store yet starts from `copy_of`'s kept store, if given."""
    path = folder(name)
    if copy_of is not None and not (path / DB_NAME).exists():
        part = path / (DB_NAME + ".part")
        shutil.copyfile(folder(copy_of + KEPT) / DB_NAME, part)
        part.replace(path / DB_NAME)
    return path
