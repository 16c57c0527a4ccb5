"""jobs: search_cache and admit

Revision ID: 0002
Revises: 0001
Create Date: 2026-12-13 12:17:31.989197
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0002'
down_revision = '0001'
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table('jobs', schema=None) as batch_op:
        batch_op.add_column(sa.Column('search_cache', sa.Boolean(), server_default=sa.true(), nullable=False))
        batch_op.add_column(sa.Column('admit', sa.Boolean(), server_default=sa.true(), nullable=False))


def downgrade() -> None:
    with op.batch_alter_table('jobs', schema=None) as batch_op:
        batch_op.drop_column('admit')
        batch_op.drop_column('search_cache')

