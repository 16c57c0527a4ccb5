"""Shared fixtures: one loaded cell per family for the whole session (as a worker keeps them), a stand-in that
never errs, and an engine with its own in-memory cache (the engine's and the families' reuse tests)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import pytest  # noqa: E402

from sim.families import load  # noqa: E402
from sim.runner import Cell  # noqa: E402
from tests.worker.rig import Rig  # noqa: E402
from worker.engine.engine import Engine  # noqa: E402
from worker.engine.store import InMemoryStore  # noqa: E402
from worker.llm.client import ChatClient  # noqa: E402
from worker.standin.server import start_in_thread  # noqa: E402

# The files that take longest (a core-minute or more), first: the suite's workers (pytest-xdist, a file each)
# start them at once and fill the rest around them, rather than ending on them.
LONGEST_FIRST = ("test_hits_under_load_sort.py", "test_hits_under_load_pack.py", "test_bench.py",
                 "test_bench_resume.py", "test_fuzz.py", "test_bench_copies.py", "test_embedded_crash.py",
                 "test_reproducible.py", "test_deployment.py", "test_search_bench.py")


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))


@pytest.fixture(scope="session")
def cells() -> dict[str, Cell]:
    return {}


@pytest.fixture
def cell_of(cells: dict[str, Cell]):
    """cell_of("sort_cubes") -> a Cell, reset by the test to the task it needs."""

    def get(name: str) -> Cell:
        if name not in cells:
            cells[name] = Cell(load(name))
        return cells[name]

    return get


@pytest.fixture(scope="session")
def standin_url():
    """A stand-in LLM server process that never errs (no mistake, and any feedback fixed), so every outcome a
    service test asserts is the planner's, not the error model's luck."""
    from devtools.procs import standin

    proc, url = standin(error_rate=0.0, fix_rate=1.0)
    yield url
    proc.stop()


@pytest.fixture(scope="session")
def standin():
    """A stand-in that never errs, in a thread of the test process."""
    url, stop = start_in_thread(seed=0, error_rate=0.0, fix_rate=1.0)
    yield url
    stop()


@pytest.fixture
def rig(standin, cells) -> Rig:  # noqa: ANN001
    eng = Engine(ChatClient(standin, "meco-standin"), "central")
    eng.cells = cells
    return Rig(eng, InMemoryStore())
