"""A cache entry outlives the twin it was validated in: under a twin with other robot limits it is not served
(neither as identical nor as a reference) until it is validated again; revalidation keeps it where its plan
still passes and removes it where it does not."""

from __future__ import annotations

from dataclasses import replace

from sim.families import load
from sim.fingerprint import fingerprint
from sim.runner import Cell
from tests.worker.rig import expert_reference
from worker.engine.engine import Engine
from worker.engine.revalidation import revalidate
from worker.engine.store import InMemoryStore


def _twin_with_limits(scale: float) -> Cell:
    """Sort's cell with every joint's velocity and acceleration limit scaled, as a changed robot model has."""
    cell = Cell(load("sort_cubes"))
    twin = cell.twin
    twin.vmax, twin.amax = twin.vmax * scale, twin.amax * scale
    twin.vlim, twin.alim = twin.vmax, twin.amax
    cell.fingerprint = fingerprint(twin)
    return cell


def test_an_entry_of_another_twin_is_served_only_once_validated_again(cells) -> None:
    ref = expert_reference(cells, "sort_cubes", 3)
    ref = replace(ref, fingerprint=cells["sort_cubes"].fingerprint)
    store = InMemoryStore()
    store.add(ref)
    store.refresh("sort_cubes", 50)
    engine = Engine(client=None, planner="central")
    assert engine.identical(store, cells["sort_cubes"], ref.spec).id == ref.id
    faster = _twin_with_limits(1.5)
    assert faster.fingerprint != cells["sort_cubes"].fingerprint
    assert store.stale_ids("sort_cubes", faster.fingerprint) == [ref.id]
    assert engine.identical(store, faster, ref.spec) is None  # stale: not served as it is
    faster.reset(ref.spec)
    assert not engine.rank_cache(store, faster, ref.spec).matches  # nor as a reference
    assert revalidate(store, faster, ref.id) is None  # a faster robot follows the same plan
    assert store.stale_ids("sort_cubes", faster.fingerprint) == []
    assert engine.identical(store, faster, ref.spec).id == ref.id
    slower = _twin_with_limits(0.5)
    why = revalidate(store, slower, ref.id)
    assert why is not None and "limit" in why, why  # its velocities pass the slower robot's limits
    assert store.get(ref.id) is None and store.cache_ids("sort_cubes") == []
