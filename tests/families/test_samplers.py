"""MeCoBench's scenes (the paper's appendix) are the default sampler; RoCoBench's layouts stay under their own
name."""

from __future__ import annotations

import math

import pytest

from sim.errors import UnknownName
from sim.families import load
from sim.families.sort_cubes.layout import PANEL_X


def test_rocobench_layouts_stay_available_under_their_own_name() -> None:
    sort, cabinet, pack = load("sort_cubes"), load("arrange_cabinet"), load("pack_grocery")
    centres = set(PANEL_X.values())
    for seed in range(20):
        assert {o.position[0] for o in sort.draw(seed, "rocobench").objects.values()} <= centres
        assert sort.draw(seed) == sort.sample(seed) != sort.draw(seed, "rocobench")
        assert pack.draw(seed, "rocobench") == pack.draw(seed)
    with pytest.raises(UnknownName, match="sampler"):
        sort.draw(0, "nope")
    # Arrange Cabinet: MeCoBench keeps the cabinet where it is and draws the mug and cup inside it.
    mecobench = [cabinet.sample(seed) for seed in range(20)]
    assert len({s.obstacles["cabinet"] for s in mecobench}) == 1
    assert len({s.objects["mug"].position for s in mecobench}) == 20
    assert all(cabinet.region_of(i, s.objects[i].position) == "cabinet" for s in mecobench for i in s.objects)
    rocobench = [cabinet.draw(seed, "rocobench") for seed in range(20)]
    assert len({s.obstacles["cabinet"] for s in rocobench}) == 20
    assert all(math.isclose(s.objects["mug"].position[0] - s.obstacles["cabinet"].position[0], 0.1)
               for s in rocobench)
