"""cache_entries.pinned: an operator's trusted entry stays in its family's cache table whatever its frequency

The cache table's ranking index leads with it (pinned first, then frequency and recency).

Revision ID: 0008
Revises: 0007
Create Date: 2026-12-22 03:00:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0008'
down_revision = '0007'
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table("cache_entries") as batch:
        batch.add_column(sa.Column("pinned", sa.Boolean(), nullable=False, server_default=sa.false()))
        batch.drop_index("ix_cache_entries_family_rank")
        batch.create_index("ix_cache_entries_family_rank", ["family", "pinned", "frequency", "recency"])


def downgrade() -> None:
    with op.batch_alter_table("cache_entries") as batch:
        batch.drop_index("ix_cache_entries_family_rank")
        batch.create_index("ix_cache_entries_family_rank", ["family", "frequency", "recency"])
        batch.drop_column("pinned")
