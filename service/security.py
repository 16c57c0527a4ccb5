"""API keys: random tokens shown once, stored as SHA-256 digests, each with a tenant and a role: viewer (reads
its tenant's cache, its stats and the dashboard in full), submit (also plans tasks, validates plans, makes
scenarios), admin (also removes, pins, exports and imports entries) or operator (an admin who also reads every
tenant's tasks, entries, stats and metrics). A tenant's keys see nothing of another tenant."""

from __future__ import annotations

import hashlib
import re
import secrets
import time
import uuid
from dataclasses import dataclass

from sqlalchemy import func, select
from sqlalchemy.orm import Session, sessionmaker

from worker.storage.models import DEFAULT_TENANT, ApiKeyRow

ROLES = ("viewer", "submit", "admin", "operator")
TOKEN_PREFIX = "meco_"
TENANT_NAME = re.compile(r"^[a-z0-9][a-z0-9_-]{0,63}$")  # no colon: a tenant's Redis keys are its prefix


@dataclass(frozen=True)
class Caller:
    """Who sent a request: the key's role and tenant."""

    role: str
    tenant: str = DEFAULT_TENANT

    @property
    def scope(self) -> str | None:
        """The tenant whose rows the caller reads; None: every tenant's (an operator)."""
        return None if self.role == "operator" else self.tenant

    def sees(self, tenant: str) -> bool:
        return self.scope is None or tenant == self.scope


ANONYMOUS = Caller("anonymous")  # no key: the default tenant's aggregates, as before there were tenants


def digest(token: str) -> str:
    return hashlib.sha256(token.encode()).hexdigest()


def check_tenant(name: str) -> str:
    if not TENANT_NAME.match(name):
        raise ValueError(f"tenant must be 1-64 lower-case letters, digits, '-' or '_' (starting with a letter or "
                         f"digit), not {name!r}")
    return name


def create_key(sm: sessionmaker[Session], role: str, tenant: str = DEFAULT_TENANT) -> str:
    if role not in ROLES:
        raise ValueError(f"role must be one of {', '.join(ROLES)}, not {role!r}")
    check_tenant(tenant)
    token = TOKEN_PREFIX + secrets.token_urlsafe(32)
    with sm.begin() as s:
        s.add(ApiKeyRow(id=uuid.uuid4().hex, prefix=token[:12], digest=digest(token), role=role, tenant=tenant,
                        created_at=time.time()))
    return token


def caller_of(sm: sessionmaker[Session], token: str) -> Caller | None:
    with sm() as s:
        row = s.execute(select(ApiKeyRow.role, ApiKeyRow.tenant).where(ApiKeyRow.digest == digest(token))).first()
    return None if row is None else Caller(row.role, row.tenant)


def key_count(sm: sessionmaker[Session]) -> int:
    with sm() as s:
        return s.execute(select(func.count()).select_from(ApiKeyRow)).scalar_one()
