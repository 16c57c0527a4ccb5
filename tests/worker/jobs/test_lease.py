"""The job lease on a real SQLite database: renewed while the job is within its time limit, then left to run out
so that another worker (or the sweeper) can claim the job again."""

from __future__ import annotations

import time

from sqlalchemy.orm import Session, sessionmaker

from worker.jobs.run import Lease, claim
from worker.storage.models import JobRow
from worker.storage.session import make_engine, migrate, sessions


def _lease_until(sm: sessionmaker[Session], job_id: str) -> float:
    with sm() as s:
        return s.get(JobRow, job_id).lease_until


def test_the_lease_is_not_renewed_past_the_jobs_deadline(tmp_path) -> None:
    url = f"sqlite:///{tmp_path / 'meco.db'}"
    migrate(url)
    sm = sessions(make_engine(url))
    with sm.begin() as s:
        s.add(JobRow(id="j1", family="sort_cubes", spec={}, planner="central", memoize=True, status="queued",
                     created_at=time.time()))
    lease_s = 0.6
    attempt = claim(sm, "j1", lease_s)
    assert attempt == 1
    deadline = time.time() + 1.5
    lease = Lease(sm, "j1", attempt, lease_s, deadline)
    seen = [_lease_until(sm, "j1")]
    lease.start()
    try:
        while time.time() < deadline + 1.5:
            time.sleep(0.05)
            seen.append(_lease_until(sm, "j1"))
    finally:
        lease.stopped.set()
    assert len(set(seen)) >= 3, "renewed while the job was within its time limit"
    assert max(seen) <= deadline + 1e-6, "no renewal reaches past the deadline"
    assert seen[-1] == max(seen) and not lease.is_alive(), "renewals stopped at the deadline"
    assert seen[-1] < time.time()
    assert claim(sm, "j1", lease_s) == 2, "the run-out lease lets another worker take the job"
