"""cache_entries: exact and context keys; jobs: search record; lfu_clocks

Identity is looked up by an indexed exact key and similarity candidates by an indexed context key (the
family's constraints, objects and obstacles and, where similarity is the point mapping, every object's
region), so neither scans the global table. Rows written before this revision get their keys from the first
worker that searches their family (computing a region needs the family). A task records its search
(search), and LFU aging counts each family's hits (lfu_clocks). The cache table, the top k by f and then by
recency, is read from an index on (family, f, recency) instead of sorting every entry of the family.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-16 20:40:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0004'
down_revision = '0003'
branch_labels = None
depends_on = None


def upgrade() -> None:
    with op.batch_alter_table('cache_entries', schema=None) as batch_op:
        batch_op.add_column(sa.Column('exact_key', sa.String(length=40), nullable=True))
        batch_op.add_column(sa.Column('context_key', sa.String(length=40), nullable=True))
        batch_op.add_column(sa.Column('recency', sa.Float(), nullable=True))
        batch_op.create_index('ix_cache_entries_family_rank', ['family', 'frequency', 'recency'], unique=False)
        batch_op.create_index('ix_cache_entries_family_exact_key', ['family', 'exact_key'], unique=False)
        batch_op.create_index('ix_cache_entries_family_context_key', ['family', 'context_key'], unique=False)
    entries = sa.table('cache_entries', sa.column('recency', sa.Float), sa.column('last_used_at', sa.Float),
                       sa.column('created_at', sa.Float))
    op.execute(entries.update().values(recency=sa.func.coalesce(entries.c.last_used_at, entries.c.created_at)))
    with op.batch_alter_table('jobs', schema=None) as batch_op:
        batch_op.add_column(sa.Column('search', sa.JSON(), nullable=True))
    op.create_table('lfu_clocks',
                    sa.Column('family', sa.String(length=64), primary_key=True),
                    sa.Column('hits', sa.Integer(), nullable=False, server_default='0'))


def downgrade() -> None:
    op.drop_table('lfu_clocks')
    with op.batch_alter_table('jobs', schema=None) as batch_op:
        batch_op.drop_column('search')
    with op.batch_alter_table('cache_entries', schema=None) as batch_op:
        batch_op.drop_index('ix_cache_entries_family_context_key')
        batch_op.drop_index('ix_cache_entries_family_exact_key')
        batch_op.drop_index('ix_cache_entries_family_rank')
        batch_op.drop_column('recency')
        batch_op.drop_column('context_key')
        batch_op.drop_column('exact_key')
