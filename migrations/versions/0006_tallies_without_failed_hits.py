"""stat_counters, stat_minutes recounted: a reuse that failed is no hit

Until this revision a task that found a reference counted as a hit whatever its outcome; it is now a hit only
when it succeeded, and a failed one counts as a failed reuse. The tallies are counted again from the jobs,
by revision 0010 (which counts them per tenant).

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-21 21:00:00
"""

from __future__ import annotations

from alembic import op
from sqlalchemy import delete

from worker.storage.models import StatCounterRow, StatMinuteRow

revision = '0006'
down_revision = '0005'
branch_labels = None
depends_on = None


def upgrade() -> None:
    conn = op.get_bind()
    conn.execute(delete(StatCounterRow.__table__))
    conn.execute(delete(StatMinuteRow.__table__))


def downgrade() -> None:
    """The recount stands: the former counts cannot be told apart from it (a failed reuse was a hit)."""
