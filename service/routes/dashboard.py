"""GET /dashboard: the page a person reads."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import HTMLResponse

from service.dashboard import render
from service.deps import RuntimeDep, SessionDep
from service.stats import cache_stats

router = APIRouter(tags=["dashboard"])


@router.get("/dashboard", response_class=HTMLResponse)
def dashboard(rt: RuntimeDep, session: SessionDep) -> HTMLResponse:
    """Cache size, hit rate, tokens and time saved, most used entries; reloads itself."""
    return HTMLResponse(render(cache_stats(session, rt.k_of)))
