"""GET /dashboard: the page a person reads, and the pictures of its entries' scenes."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Depends, HTTPException, Path, Query, Response
from fastapi.responses import HTMLResponse, RedirectResponse

from service.board import ask_for_pictures, read_board
from service.crud import entry_row
from service.dashboard import render
from service.deps import KEY_COOKIE, PageCaller, RuntimeDep, SessionDep, reader, require_page_viewer
from service.security import Caller, caller_of
from worker.storage import thumbnails

router = APIRouter(tags=["dashboard"])
EntryId = Annotated[str, Path(min_length=1, max_length=64, pattern=r"^[0-9a-f]+$")]
COOKIE_AGE_S = 12 * 3600


@router.get("/dashboard", response_class=HTMLResponse)
def dashboard(rt: RuntimeDep, session: SessionDep, caller: PageCaller,
              key: Annotated[str | None, Query(max_length=200, description="an API key: kept in a cookie for the "
                                                                            "page's reloads, then dropped from the "
                                                                            "address")] = None) -> Response:
    """The cache's numbers, its hit rate over time and planning time by source, of the key's tenant (an
    operator's: of all; no key: of the default tenant); with a key also the most used entries with a picture of
    their scene and the last tasks. Reloads itself. Entries without a picture get a
    render job (the workers draw it)."""
    if key is not None:
        if caller_of(rt.sessions, key) is None:
            raise HTTPException(401, "unknown API key")
        out = RedirectResponse("/dashboard", status_code=303)
        out.set_cookie(KEY_COOKIE, key, max_age=COOKIE_AGE_S, httponly=True, samesite="strict")
        return out
    who = reader(caller)
    board = read_board(session, rt.k_of, entries=caller is not None, tenant=who.scope)
    missing = {e.id: f for f, entries in board.stats.top_entries.items() for e in entries
               if e.id not in board.pictures}
    if missing:
        ask_for_pictures(rt.sessions, missing, rt.dispatcher.offer, who.tenant)
    return HTMLResponse(render(board))


@router.get("/dashboard/thumbnails/{entry_id}.png", include_in_schema=False)
def thumbnail(entry_id: EntryId, session: SessionDep,
              caller: Annotated[Caller, Depends(require_page_viewer)]) -> Response:
    """A cache entry's scene as a worker rendered it; 404 until it has, and for another tenant's entry."""
    png = thumbnails.png_of(session.connection(), entry_id) if entry_row(session, entry_id, caller) else None
    if png is None:
        raise HTTPException(404, f"no picture of entry {entry_id} (yet)")
    return Response(png, media_type="image/png", headers={"Cache-Control": "private, max-age=3600"})
