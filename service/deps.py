"""Dependencies of the routes: the runtime, a database session, and the API key checks by role (each gives the
caller: its role and tenant)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, HTTPException, Request, status
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from service.runtime import Runtime
from service.security import ANONYMOUS, Caller, caller_of

bearer = HTTPBearer(auto_error=False, description="an API key made with `meco keys create`")


def get_runtime(request: Request) -> Runtime:
    return request.app.state.runtime


RuntimeDep = Annotated[Runtime, Depends(get_runtime)]


def get_session(rt: RuntimeDep) -> Iterator[Session]:
    with rt.sessions() as s:
        yield s


SessionDep = Annotated[Session, Depends(get_session)]


KEY_COOKIE = "meco_key"  # the dashboard's key, set by /dashboard?key=... (a browser sends no Authorization header)


def _caller(rt: RuntimeDep, cred: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> Caller:
    if cred is None or not cred.credentials:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "missing API key: send Authorization: Bearer <key>",
                            headers={"WWW-Authenticate": "Bearer"})
    caller = caller_of(rt.sessions, cred.credentials)
    if caller is None:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "unknown API key", headers={"WWW-Authenticate": "Bearer"})
    return caller


def optional_caller(rt: RuntimeDep,
                    cred: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> Caller | None:
    """The caller where an answer shows more to a key holder than to anyone (no key: None; an unknown one: 401)."""
    return None if cred is None or not cred.credentials else _caller(rt, cred)


def page_caller(rt: RuntimeDep, request: Request,
                cred: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> Caller | None:
    """The dashboard's reader: the key sent, or the one its cookie keeps (only the page's own routes read the
    cookie, so no API call can be made with it from another site); None: anyone."""
    if cred is not None and cred.credentials:
        return _caller(rt, cred)
    cookie = request.cookies.get(KEY_COOKIE)
    return caller_of(rt.sessions, cookie) if cookie else None


def require_viewer(caller: Annotated[Caller, Depends(_caller)]) -> Caller:
    return caller


def require_page_viewer(caller: Annotated[Caller | None, Depends(page_caller)]) -> Caller:
    if caller is None:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "missing API key: open /dashboard?key=<key> first, or send "
                            "Authorization: Bearer <key>", headers={"WWW-Authenticate": "Bearer"})
    return caller


def require_submit(caller: Annotated[Caller, Depends(_caller)]) -> Caller:
    if caller.role == "viewer":
        raise HTTPException(status.HTTP_403_FORBIDDEN, "this call needs a submit or admin key; a viewer key reads only")
    return caller


def require_admin(caller: Annotated[Caller, Depends(_caller)]) -> Caller:
    if caller.role not in ("admin", "operator"):
        raise HTTPException(status.HTTP_403_FORBIDDEN, "this call needs an admin key")
    return caller


def reader(caller: Caller | None) -> Caller:
    """Whose numbers an answer open to anyone shows: the key's, or without one the default tenant's."""
    return caller or ANONYMOUS


OptionalCaller = Annotated[Caller | None, Depends(optional_caller)]
PageCaller = Annotated[Caller | None, Depends(page_caller)]
Viewer = Annotated[Caller, Depends(require_viewer)]
Submitter = Annotated[Caller, Depends(require_submit)]
Admin = Annotated[Caller, Depends(require_admin)]
