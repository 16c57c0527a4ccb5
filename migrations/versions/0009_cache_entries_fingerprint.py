"""cache_entries.fingerprint: the twin that validated an entry (sim/fingerprint.py)

Entries of earlier revisions were validated by a twin nobody recorded: they get the fingerprint STALE, which no
twin has, so they are not served until `meco cache revalidate` checks them in the running twin.

Revision ID: 0009
Revises: 0008
Create Date: 2026-12-22 03:10:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0009'
down_revision = '0008'
branch_labels = None
depends_on = None


STALE = "before-0009"


def upgrade() -> None:
    op.add_column("cache_entries", sa.Column("fingerprint", sa.String(24), nullable=True))
    op.execute(sa.table("cache_entries", sa.column("fingerprint", sa.String)).update().values(fingerprint=STALE))


def downgrade() -> None:
    op.drop_column("cache_entries", "fingerprint")
