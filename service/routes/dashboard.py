"""GET /dashboard: the page a person reads, and the pictures of its entries' scenes."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, HTTPException, Path, Response
from fastapi.responses import HTMLResponse

from service.board import ask_for_pictures, read_board
from service.dashboard import render
from service.deps import RuntimeDep, SessionDep
from worker.storage import thumbnails

router = APIRouter(tags=["dashboard"])
EntryId = Annotated[str, Path(min_length=1, max_length=64, pattern=r"^[0-9a-f]+$")]


@router.get("/dashboard", response_class=HTMLResponse)
def dashboard(rt: RuntimeDep, session: SessionDep) -> HTMLResponse:
    """The cache's numbers, its hit rate over time, planning time by source, the most used entries and the last
    tasks; reloads itself. Entries without a picture get a render job (the workers draw it)."""
    board = read_board(session, rt.k_of)
    missing = {e.id: f for f, entries in board.stats.top_entries.items() for e in entries
               if e.id not in board.pictures}
    if missing:
        ask_for_pictures(rt.sessions, missing, rt.dispatcher.offer)
    return HTMLResponse(render(board))


@router.get("/dashboard/thumbnails/{entry_id}.png", include_in_schema=False)
def thumbnail(entry_id: EntryId, session: SessionDep) -> Response:
    """A cache entry's scene as a worker rendered it; 404 until it has."""
    png = thumbnails.png_of(session.connection(), entry_id)
    if png is None:
        raise HTTPException(404, f"no picture of entry {entry_id} (yet)")
    return Response(png, media_type="image/png", headers={"Cache-Control": "max-age=3600"})
