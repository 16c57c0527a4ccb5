"""API keys: random tokens shown once, stored as SHA-256 digests, each with a role: viewer (reads the cache, its
stats and the dashboard in full), submit (also plans tasks, validates plans, makes scenarios) or admin (also
removes entries)."""

from __future__ import annotations

import hashlib
import secrets
import time
import uuid

from sqlalchemy import func, select
from sqlalchemy.orm import Session, sessionmaker

from worker.storage.models import ApiKeyRow

ROLES = ("viewer", "submit", "admin")
TOKEN_PREFIX = "meco_"


def digest(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def create_key(sm: sessionmaker[Session], role: str) -> str:
    if role not in ROLES:
        raise ValueError(f"role must be one of {', '.join(ROLES)}, not {role!r}")
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    with sm.begin() as s:
        s.add(ApiKeyRow(id=uuid.uuid4().hex, prefix=token[:12], digest=digest(token), role=role,
                        created_at=time.time()))
    return token


def role_of(sm: sessionmaker[Session], token: str) -> str | None:
    with sm() as s:
        return s.execute(select(ApiKeyRow.role).where(ApiKeyRow.digest == digest(token))).scalar_one_or_none()


def key_count(sm: sessionmaker[Session]) -> int:
    with sm() as s:
        return s.execute(select(func.count()).select_from(ApiKeyRow)).scalar_one()
