"""The stand-in plans from the prompt alone: a family's parse_description(describe(state)) must give the
expert the same step it takes on the twin's own state."""

from __future__ import annotations

import numpy as np
import pytest

from sim.families import ALL
from sim.seeds import Seeds


def _same_step(family, state) -> None:
    expected = family.expert_step(state)
    got = family.expert_step(family.parse_description(family.describe(state)))
    assert [(a.verb, a.obj, a.target) for a in got.actions.values()] == \
        [(a.verb, a.obj, a.target) for a in expected.actions.values()]
    for agent, action in expected.actions.items():
        if action.path is not None:
            np.testing.assert_allclose(got.actions[agent].path, action.path, atol=0.02)


@pytest.mark.parametrize("name", sorted(ALL))
def test_scene_text_gives_the_expert_step_for_several_seeds(name: str, cell_of) -> None:
    cell = cell_of(name)
    for seed in range(6):
        cell.reset(cell.family.sample(seed))
        _same_step(cell.family, cell.twin.state())


@pytest.mark.parametrize("name", sorted(ALL))
def test_scene_text_gives_the_expert_step_along_a_task(name: str, cell_of) -> None:
    """Later states too: items in slots, cubes on plates, grippers away from home."""
    cell = cell_of(name)
    family = cell.family
    cell.reset(family.sample(3))
    for k in range(family.max_steps):
        state = cell.twin.state()
        if family.success(state):
            break
        _same_step(family, state)
        assert cell.run_step(family.expert_step(state), Seeds(3, step=k)).ok
    assert family.success(cell.twin.state())


@pytest.mark.parametrize("name", sorted(ALL))
def test_parse_description_rejects_text_without_a_scene(name: str) -> None:
    with pytest.raises(ValueError):
        ALL[name]().parse_description("[Scene description]\nnothing here")
