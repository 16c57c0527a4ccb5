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


def _role(rt: RuntimeDep, cred: Annotated[HTTPAuthorizationCredentials | None, Depends(bearer)]) -> str:
    if cred is None or not cred.credentials:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "missing API key: send Authorization: Bearer <key>",
                            headers={"WWW-Authenticate": "Bearer"})
    role = role_of(rt.sessions, cred.credentials)
    if role is None:
        raise HTTPException(status.HTTP_401_UNAUTHORIZED, "unknown API key", headers={"WWW-Authenticate": "Bearer"})
    return role


def require_submit(role: Annotated[str, Depends(_role)]) -> str:
    return role


def require_admin(role: Annotated[str, Depends(_role)]) -> str:
    if role != "admin":
        raise HTTPException(status.HTTP_403_FORBIDDEN, "this call needs an admin key")
    return role
