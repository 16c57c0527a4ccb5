"""A scene is its spec: the spec a solved task returns, posted again without its scene seed, builds the same
twin, for every registered family (the toy one included); what the reset draws beyond poses is stated in it."""

from __future__ import annotations

import numpy as np
import pytest

from sim.families import BUILT_IN, load
from sim.runner import Cell
from sim.task import TaskSpec
from worker.engine.task_model import exact_key

FAMILIES = [*sorted(BUILT_IN), "toy"]


def _state_vector(cell: Cell) -> np.ndarray:
    state = cell.twin.state()
    parts = [np.concatenate([o.position, o.quat]) for _, o in sorted(state.objects.items())]
    parts += [np.concatenate([o.position, o.quat]) for _, o in sorted(state.obstacles.items())]
    return np.concatenate(parts)


@pytest.mark.parametrize("name", FAMILIES)
def test_a_returned_spec_without_its_seed_builds_the_same_scene(name: str, cells, request) -> None:  # noqa: ANN001
    if name == "toy":
        request.getfixturevalue("toy_registered")
    cell = cells.setdefault(name, Cell(load(name)))
    for seed in (1, 16):
        seeded = cell.family.sample(seed)
        raw = seeded.to_dict()
        raw.pop("scene_seed")
        posted = cell.family.stated(TaskSpec.from_dict(raw))  # as the worker takes a POSTed spec
        cell.reset(seeded)
        want = _state_vector(cell)
        cell.reset(posted)
        np.testing.assert_allclose(_state_vector(cell), want, atol=1e-9, err_msg=f"{name} seed {seed}")
        assert exact_key(posted) == exact_key(cell.family.stated(seeded))


def test_move_ropes_push_is_stated_and_the_identity_key_tells_two_pushes_apart(cells) -> None:  # noqa: ANN001
    family = load("move_rope")
    seeded = family.sample(16)
    assert set(seeded.params) == {p.name for p in family.scene_params}
    bare = TaskSpec(seeded.family, seeded.objects, seeded.obstacles)  # poses only: the default push
    stated = family.stated(bare)
    assert stated.params == {p.name: p.default for p in family.scene_params} != seeded.params
    assert exact_key(stated) != exact_key(seeded)
    # An entry stored before parameters were stated carries its seed, which still draws its push.
    old = TaskSpec(seeded.family, seeded.objects, seeded.obstacles, seed=16)
    assert family.stated(old).params == seeded.params
    cell = cells.setdefault("move_rope", Cell(load("move_rope")))
    cell.reset(seeded)
    ends = {e: cell.twin.state().objects[e].position.copy() for e in ("rope_front_end", "rope_back_end")}
    cell.reset(bare)
    moved = max(float(np.linalg.norm(cell.twin.state().objects[e].position - p)) for e, p in ends.items())
    assert moved > 0.005, "another push curves the rope otherwise"
