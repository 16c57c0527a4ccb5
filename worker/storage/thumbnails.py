"""Pictures of cache entries' scenes for the dashboard. The service asks for one (a row without a picture, and a
job of kind "thumbnail" that a worker runs, since only workers load MuJoCo); the worker stores the PNG here, and
the service serves it from here. A request whose picture has not come within RETRY_S is made again."""

from __future__ import annotations

import time

from sqlalchemy import Connection, select, update

from worker.storage.models import EntryThumbnailRow, table_of
from worker.storage.session import upsert

RETRY_S = 120.0  # a render asked for this long ago without a picture is asked for again [s]
SIZE = (240, 180)  # width, height [px]
CAMERA = "teaser"
TABLE = table_of(EntryThumbnailRow)


def wanted(conn: Connection, entry_ids: list[str], now: float | None = None) -> list[str]:
    """Of these entries, those whose picture must be asked for now (none yet, or its request went stale); they
    are marked as asked for, so concurrent callers ask once."""
    now = time.time() if now is None else now
    out = []
    for entry_id in entry_ids:
        added = conn.execute(upsert(conn, TABLE).values(entry_id=entry_id, requested_at=now)
                             .on_conflict_do_nothing(index_elements=["entry_id"])
                             .returning(EntryThumbnailRow.entry_id)).first()
        if added is not None:
            out.append(entry_id)
            continue
        stale = conn.execute(update(EntryThumbnailRow).where(
            EntryThumbnailRow.entry_id == entry_id, EntryThumbnailRow.png.is_(None),
            EntryThumbnailRow.requested_at < now - RETRY_S).values(requested_at=now))
        if stale.rowcount == 1:
            out.append(entry_id)
    return out


def save(conn: Connection, entry_id: str, png: bytes) -> None:
    conn.execute(upsert(conn, TABLE)
                 .values(entry_id=entry_id, png=png, requested_at=time.time(), rendered_at=time.time())
                 .on_conflict_do_update(index_elements=["entry_id"], set_={"png": png, "rendered_at": time.time()}))


def rendered(conn: Connection, entry_ids: list[str]) -> set[str]:
    """Those of these entries whose picture is there."""
    if not entry_ids:
        return set()
    return set(conn.execute(select(EntryThumbnailRow.entry_id).where(
        EntryThumbnailRow.entry_id.in_(entry_ids), EntryThumbnailRow.png.is_not(None))).scalars())


def png_of(conn: Connection, entry_id: str) -> bytes | None:
    return conn.execute(select(EntryThumbnailRow.png).where(EntryThumbnailRow.entry_id == entry_id)).scalar()
