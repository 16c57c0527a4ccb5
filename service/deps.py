"""Dependencies of the routes: the runtime, a database session, and the API key checks by role."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, HTTPException, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from service.runtime import Runtime
from service.security import role_of

bearer = HTTPBearer(auto_error=False, description="an API key made with `meco keys create`")


def get_runtime(request: Request) -> Runtime:
    return request.app.state.runtime


RuntimeDep = Annotated[Runtime, Depends(get_runtime)]


def get_session(rt: RuntimeDep) -> Iterator[Session]:
    with rt.sessions() as s:
        yield s


SessionDep = Annotated[Session, Depends(get_session)]


KEY_COOKIE = "meco_key"  # the dashboard's key, set by /dashboard?key=... (a browser sends no Authorization header)


def _role(rt: RuntimeDep, cred: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> str:
    if cred is None or not cred.credentials:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "missing API key: send Authorization: Bearer <key>",
                            headers={"WWW-Authenticate": "Bearer"})
    role = role_of(rt.sessions, cred.credentials)
    if role is None:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "unknown API key", headers={"WWW-Authenticate": "Bearer"})
    return role


def optional_role(rt: RuntimeDep, cred: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> str | None:
    """The key's role where an answer shows more to a key holder than to anyone (no key: None; an unknown one: 401)."""
    return None if cred is None or not cred.credentials else _role(rt, cred)


def page_role(rt: RuntimeDep, request: Request,
              cred: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> str | None:
    """The dashboard's reader: the key sent, or the one its cookie keeps (only the page's own routes read the
    cookie, so no API call can be made with it from another site); None: anyone."""
    if cred is not None and cred.credentials:
        return _role(rt, cred)
    cookie = request.cookies.get(KEY_COOKIE)
    return role_of(rt.sessions, cookie) if cookie else None


def require_viewer(role: Annotated[str, Depends(_role)]) -> str:
    return role


def require_page_viewer(role: Annotated[str | None, Depends(page_role)]) -> str:
    if role is None:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "missing API key: open /dashboard?key=<key> first, or send "
                            "Authorization: Bearer <key>", headers={"WWW-Authenticate": "Bearer"})
    return role


def require_submit(role: Annotated[str, Depends(_role)]) -> str:
    if role == "viewer":
        raise HTTPException(status.HTTP_403_FORBIDDEN, "this call needs a submit or admin key; a viewer key reads only")
    return role


def require_admin(role: Annotated[str, Depends(_role)]) -> str:
    if role != "admin":
        raise HTTPException(status.HTTP_403_FORBIDDEN, "this call needs an admin key")
    return role


OptionalRole = Annotated[str | None, Depends(optional_role)]
PageRole = Annotated[str | None, Depends(page_role)]
