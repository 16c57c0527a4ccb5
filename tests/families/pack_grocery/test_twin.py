"""Pack Grocery in the twin: what its success rule says of a scene not yet packed, and its scene text read back."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture
def cell(cell_of):
    cell = cell_of("pack_grocery")
    cell.reset(cell.family.sample(0))
    return cell


def test_a_scene_not_yet_packed_names_every_item_left_out_with_the_rule(cell) -> None:
    state = cell.twin.state()
    assert not cell.family.success(state)
    unmet = cell.family.unmet(state)
    assert [line.split(" ")[0] for line in unmet] == list(cell.family.objects)
    assert all("not in the bin" in line and "within 0.06 m" in line for line in unmet)


def test_the_scene_text_reads_back_each_item_where_it_lies(cell) -> None:
    """The stand-in plans from the text: each item where the prompt puts it, to the centimetre, and on what."""
    state = cell.twin.state()
    parsed = cell.family.parse_description(cell.family.describe(state))
    for item in cell.family.objects:
        assert np.allclose(parsed.objects[item].position[:2], state.objects[item].position[:2], atol=0.006), item
    said = [line for line in cell.family.describe(state).splitlines() if line.split(":")[0] in cell.family.objects]
    assert len(said) == len(cell.family.objects) and all(line.endswith("on table") for line in said)
