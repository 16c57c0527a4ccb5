"""tenants: every API key, job and cache entry belongs to one; LFU clocks and tallies are kept per tenant

Every existing row moves to the default tenant (the embedded default's only one). The cache's indexes lead with
the tenant, as every read of the cache names it. lfu_clocks, stat_counters and stat_minutes get the tenant in
their primary key: the clocks are copied, the tallies counted again from the jobs (what they were made from).

Revision ID: 0010
Revises: 0009
Create Date: 2026-12-22 04:30:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

from worker.storage.models import DEFAULT_TENANT
from worker.storage.tallies import backfill

revision = '0010'
down_revision = '0009'
branch_labels = None
depends_on = None

ENTRY_INDEXES = {"frequency": ["frequency"], "rank": ["pinned", "frequency", "recency"],
                 "exact_key": ["exact_key"], "context_key": ["context_key"]}


def _tenant(primary_key: bool = False) -> sa.Column:
    if primary_key:
        return sa.Column("tenant", sa.String(64), primary_key=True)
    return sa.Column("tenant", sa.String(64), nullable=False, server_default=DEFAULT_TENANT)


def _tally_tables(tenanted: bool) -> None:
    first = [_tenant(True)] if tenanted else []
    op.create_table('stat_counters', *first,
                    sa.Column('family', sa.String(length=64), primary_key=True),
                    sa.Column('name', sa.String(length=32), primary_key=True),
                    sa.Column('source', sa.String(length=16), primary_key=True, server_default=''),
                    sa.Column('le', sa.String(length=16), primary_key=True, server_default=''),
                    sa.Column('value', sa.Float(), nullable=False, server_default='0'))
    op.create_table('stat_minutes', *([_tenant(True)] if tenanted else []),
                    sa.Column('family', sa.String(length=64), primary_key=True),
                    sa.Column('minute', sa.Integer(), primary_key=True, autoincrement=False),
                    sa.Column('hits', sa.Integer(), nullable=False, server_default='0'),
                    sa.Column('misses', sa.Integer(), nullable=False, server_default='0'),
                    sa.Column('near_misses', sa.Integer(), nullable=False, server_default='0'),
                    sa.Column('tokens', sa.Integer(), nullable=False, server_default='0'))


def _clocks(tenanted: bool) -> None:
    """lfu_clocks remade with (or without) the tenant in its key, its rows kept (summed over tenants going back)."""
    conn = op.get_bind()
    rows = conn.execute(sa.text("SELECT family, SUM(hits) FROM lfu_clocks GROUP BY family")).all()
    op.drop_table('lfu_clocks')
    op.create_table('lfu_clocks', *([_tenant(True)] if tenanted else []),
                    sa.Column('family', sa.String(length=64), primary_key=True),
                    sa.Column('hits', sa.Integer(), nullable=False))
    clocks = sa.table("lfu_clocks", *([sa.column("tenant")] if tenanted else []), sa.column("family"),
                      sa.column("hits"))
    if rows:
        conn.execute(clocks.insert(), [{**({"tenant": DEFAULT_TENANT} if tenanted else {}), "family": f,
                                        "hits": int(n or 0)} for f, n in rows])


def upgrade() -> None:
    for table in ("api_keys", "jobs", "cache_entries"):
        op.add_column(table, _tenant())
    op.create_index('ix_jobs_tenant_kind_created_at', 'jobs', ['tenant', 'kind', 'created_at'])
    for name, cols in ENTRY_INDEXES.items():
        op.drop_index(f'ix_cache_entries_family_{name}', table_name='cache_entries')
        op.create_index(f'ix_cache_entries_tenant_family_{name}', 'cache_entries', ['tenant', 'family', *cols])
    _clocks(tenanted=True)
    op.drop_table('stat_minutes')
    op.drop_table('stat_counters')
    _tally_tables(tenanted=True)
    backfill(op.get_bind())


def downgrade() -> None:
    """Back to one cache for everyone: every tenant's rows stay, the tallies are merged by family."""
    conn = op.get_bind()
    counters = conn.execute(sa.text("SELECT family, name, source, le, SUM(value) FROM stat_counters "
                                    "GROUP BY family, name, source, le")).all()
    minutes = conn.execute(sa.text("SELECT family, minute, SUM(hits), SUM(misses), SUM(near_misses), SUM(tokens) "
                                   "FROM stat_minutes GROUP BY family, minute")).all()
    op.drop_table('stat_minutes')
    op.drop_table('stat_counters')
    _tally_tables(tenanted=False)
    if counters:
        conn.execute(sa.table("stat_counters", *map(sa.column, ("family", "name", "source", "le", "value")))
                     .insert(), [dict(zip(("family", "name", "source", "le", "value"), r, strict=True))
                                 for r in counters])
    if minutes:
        cols = ("family", "minute", "hits", "misses", "near_misses", "tokens")
        conn.execute(sa.table("stat_minutes", *map(sa.column, cols)).insert(),
                     [dict(zip(cols, r, strict=True)) for r in minutes])
    _clocks(tenanted=False)
    for name, cols in ENTRY_INDEXES.items():
        op.drop_index(f'ix_cache_entries_tenant_family_{name}', table_name='cache_entries')
        op.create_index(f'ix_cache_entries_family_{name}', 'cache_entries', ['family', *cols])
    op.drop_index('ix_jobs_tenant_kind_created_at', table_name='jobs')
    for table in ("cache_entries", "jobs", "api_keys"):
        with op.batch_alter_table(table) as batch:
            batch.drop_column("tenant")
