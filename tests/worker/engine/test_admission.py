"""Selective caching against the stand-in's poor plans: a success longer than S_base (a needless hand-over) is
refused with its reason, one at S_base is admitted, so admission is what keeps cached plans short."""

from __future__ import annotations

import pytest

from worker.engine.engine import Engine
from worker.engine.store import InMemoryStore
from worker.llm.client import ChatClient
from worker.standin.server import start_in_thread


@pytest.fixture(scope="module")
def poor_standin():
    """Never wrong, but a right answer is a poor (detour) one three times in ten."""
    url, stop = start_in_thread(seed=0, error_rate=0.0, fix_rate=1.0, poor_rate=0.3)
    yield url
    stop()


def test_successes_longer_than_s_base_are_refused_and_the_rest_admitted(poor_standin, cells) -> None:  # noqa: ANN001
    engine = Engine(ChatClient(poor_standin, "meco-standin"), "central")
    engine.cells = cells
    store = InMemoryStore()
    family = engine.cell("sort_cubes").family
    outcomes = []
    for seed in range(4):
        spec = family.sample(seed)
        solution = engine.solve(store, spec, search_cache=False, seed=seed)
        outcomes.append((solution, len(solution.plan.steps), family.s_base(spec)))
    for solution, steps, s_base in outcomes:
        assert solution.admission is not None
        if not solution.success:
            assert not solution.admission.admitted
        elif steps > s_base:
            assert not solution.admission.admitted
            assert f"S={steps} > S_base={s_base}" in solution.admission.reason
        else:
            assert solution.admission.admitted, solution.admission.reason
    longer = sum(s.success and steps > s_base for s, steps, s_base in outcomes)
    assert 0 < longer < len(outcomes)  # seeded: some detoured, some not, so both branches ran
    assert len(store.global_table("sort_cubes")) == sum(s.admission.admitted for s, _, _ in outcomes)
