"""What the engine tests share: a stand-in that never errs, in a thread of the test process, and an engine
with its own in-memory cache."""

from __future__ import annotations

import pytest

from tests.worker.rig import Rig
from worker.engine.engine import Engine
from worker.engine.store import InMemoryStore
from worker.llm.client import ChatClient
from worker.standin.server import start_in_thread


@pytest.fixture(scope="session")
def standin():
    url, stop = start_in_thread(seed=0, error_rate=0.0, fix_rate=1.0)
    yield url
    stop()


@pytest.fixture
def rig(standin, cells) -> Rig:  # noqa: ANN001
    eng = Engine(ChatClient(standin, "meco-standin"), "central")
    eng.cells = cells
    return Rig(eng, InMemoryStore())
