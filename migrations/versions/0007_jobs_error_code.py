"""jobs.error_code: why a failed job failed, as a client branches on it (sim.errors.ErrorCode)

Failed jobs of earlier revisions get the code their message says: a worker given up on, an LLM outage, a refused
scene, an unfinished plan; any other is INTERNAL_ERROR.

Revision ID: 0007
Revises: 0006
Create Date: 2026-12-22 02:10:00
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = '0007'
down_revision = '0006'
branch_labels = None
depends_on = None

jobs = sa.table("jobs", sa.column("status", sa.String), sa.column("error", sa.Text),
                sa.column("error_code", sa.String))

# (message prefix, code), first match wins; the messages are those the worker wrote before this revision.
FROM_MESSAGE = (("gave up after", "WORKER_LOST"), ("LLMError", "LLM_UNAVAILABLE"),
                ("the scene is refused", "INVALID_REQUEST"), ("the plan does not read back", "INVALID_MOTION_PLAN"),
                ("the task is not complete", "PLANNING_FAILED"))


def upgrade() -> None:
    op.add_column("jobs", sa.Column("error_code", sa.String(32), nullable=True))
    failed = (jobs.c.status == "failed") & jobs.c.error_code.is_(None)
    for prefix, code in FROM_MESSAGE:
        op.execute(jobs.update().where(failed, jobs.c.error.like(f"{prefix}%")).values(error_code=code))
    op.execute(jobs.update().where(failed).values(error_code="INTERNAL_ERROR"))


def downgrade() -> None:
    op.drop_column("jobs", "error_code")
