"""stat_counters, stat_minutes: running tallies of the tasks; entry_thumbnails; jobs by kind and age

The cache stats and /metrics read running totals kept as jobs commit (counters, a planning-time histogram by
source, a per-minute series) instead of scanning every finished job; the jobs that finished before it are
tallied by revision 0010, which keeps the tallies per tenant (the code that counts writes that revision's
rows). The dashboard shows each top entry's scene as a picture a worker rendered (entry_thumbnails) and the
last tasks (an index on jobs' kind and creation time); the live jobs are counted through a partial index on
them.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-16 21:00:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

from worker.storage.models import ACTIVE_JOBS

revision = '0005'
down_revision = '0004'
branch_labels = None
depends_on = None


def upgrade() -> None:
    op.create_table('stat_counters',
                    sa.Column('family', sa.String(length=64), primary_key=True),
                    sa.Column('name', sa.String(length=32), primary_key=True),
                    sa.Column('source', sa.String(length=16), primary_key=True, server_default=''),
                    sa.Column('le', sa.String(length=16), primary_key=True, server_default=''),
                    sa.Column('value', sa.Float(), nullable=False, server_default='0'))
    op.create_table('stat_minutes',
                    sa.Column('family', sa.String(length=64), primary_key=True),
                    sa.Column('minute', sa.Integer(), primary_key=True, autoincrement=False),
                    sa.Column('hits', sa.Integer(), nullable=False, server_default='0'),
                    sa.Column('misses', sa.Integer(), nullable=False, server_default='0'),
                    sa.Column('near_misses', sa.Integer(), nullable=False, server_default='0'),
                    sa.Column('tokens', sa.Integer(), nullable=False, server_default='0'))
    op.create_table('entry_thumbnails',
                    sa.Column('entry_id', sa.String(length=32), primary_key=True),
                    sa.Column('png', sa.LargeBinary(), nullable=True),
                    sa.Column('requested_at', sa.Float(), nullable=False),
                    sa.Column('rendered_at', sa.Float(), nullable=True))
    op.create_index('ix_jobs_kind_created_at', 'jobs', ['kind', 'created_at'], unique=False)
    op.create_index('ix_jobs_active', 'jobs', ['family', 'status', 'kind'], unique=False,
                    sqlite_where=ACTIVE_JOBS, postgresql_where=ACTIVE_JOBS)


def downgrade() -> None:
    op.drop_index('ix_jobs_active', table_name='jobs')
    op.drop_index('ix_jobs_kind_created_at', table_name='jobs')
    op.drop_table('entry_thumbnails')
    op.drop_table('stat_minutes')
    op.drop_table('stat_counters')
