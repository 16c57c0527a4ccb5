"""The sweeper over a real SQLite database: a job whose lease ran out is queued again (and given up after
MAX_ATTEMPTS), a queued job without a live message is sent again, an unsent one is retried."""

from __future__ import annotations

import time

import pytest

from worker.jobs.dispatch import GAVE_UP, MAX_ATTEMPTS, Dispatcher
from worker.jobs.sweeper import sweep
from worker.storage.models import JobRow
from worker.storage.session import make_engine, migrate, sessions


class Recorder(Dispatcher):
    """A dispatcher that records what it is sent and says which queued jobs it holds no message for."""

    def __init__(self, live: set[str] = frozenset(), down: bool = False) -> None:
        super().__init__()
        self.sent: list[str] = []
        self.live, self.down = set(live), down

    def submit(self, job_id: str) -> None:
        if self.down:
            raise ConnectionError("broker down")
        self.sent.append(job_id)
        self.live.add(job_id)

    def workers_alive(self) -> bool:
        return True

    def lost(self, queued: list[str]) -> list[str]:
        return [j for j in queued if j not in self.live]


@pytest.fixture
def sm(tmp_path):  # noqa: ANN001
    url = f"sqlite:///{tmp_path / 'meco.db'}"
    migrate(url)
    return sessions(make_engine(url))


def _add(sm, job_id: str, status: str, attempt: int = 0, lease_until: float | None = None) -> None:  # noqa: ANN001
    with sm.begin() as s:
        s.add(JobRow(id=job_id, family="sort_cubes", spec={"family": "sort_cubes", "scene_seed": 1}, planner="central",
                     memoize=True, status=status, attempt=attempt, lease_until=lease_until, created_at=time.time()))


def _status(sm, job_id: str) -> tuple[str, str | None]:  # noqa: ANN001
    with sm() as s:
        row = s.get(JobRow, job_id)
        assert (row.error_code is None) == (row.status != "failed"), "a failed job, and only one, has a code"
        return row.status, row.error


def test_expired_leases_are_queued_again_and_given_up_at_the_limit(sm) -> None:
    past, future = time.time() - 5, time.time() + 60
    _add(sm, "dead", "running", attempt=1, lease_until=past)
    _add(sm, "alive", "running", attempt=1, lease_until=future)
    _add(sm, "hopeless", "running", attempt=MAX_ATTEMPTS, lease_until=past)
    rec = Recorder(live={"alive"})
    assert sweep(sm, rec) == 1 and rec.sent == ["dead"]
    assert _status(sm, "dead") == ("queued", None) and _status(sm, "alive") == ("running", None)
    assert _status(sm, "hopeless") == ("failed", GAVE_UP)
    assert sweep(sm, rec) == 0  # nothing new: "dead" now has a live message


def test_queued_jobs_without_a_message_are_sent_and_unsent_ones_retried(sm) -> None:
    for job in ("a", "b", "c"):
        _add(sm, job, "queued")
    rec = Recorder(live={"a"}, down=True)
    rec.offer("c")  # the broker is down: the route leaves it to the sweeper
    assert rec.unsent == {"c"} and sweep(sm, rec) == 0 and rec.unsent == {"b", "c"}
    rec.down = False
    assert sweep(sm, rec) == 2 and sorted(rec.sent) == ["b", "c"] and not rec.unsent
