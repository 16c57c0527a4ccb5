"""MeCoBench's scenes (the paper's appendix) as the default sampler, RoCoBench's layout under its own name."""

from __future__ import annotations

import math

import pytest

from sim.errors import UnknownName
from sim.families import load
from sim.families.move_rope import WALL_Z
from sim.families.sort_cubes import PANEL_X, REGION_X
from worker.engine.similarity import displacement, point_mapping


def test_sort_cubes_lie_at_random_inside_three_of_the_four_regions_and_pi_compares_seven() -> None:
    family = load("sort_cubes")
    specs = [family.sample(seed) for seed in range(200)]
    xs = {region: [] for region in REGION_X}
    for spec in specs:
        regions = [family.region_of(c, spec.objects[c].position) for c in family.objects]
        assert len(set(regions)) == 3 and set(regions) <= set(REGION_X)
        for cube, region in zip(family.objects, regions, strict=True):
            xs[region].append(spec.objects[cube].position[0])
    for region, values in xs.items():  # every region used, at spread-out positions, not at the panel centre
        lo, hi = REGION_X[region]
        assert len(values) > 50 and max(values) - min(values) > 0.6 * (hi - lo), region
    assert family.region_of("blue_square", (PANEL_X["panel4"] + 0.1, 0.55, 0.2)) == "panel4"  # a plate
    assert family.region_of("blue_square", (PANEL_X["panel4"] + 0.2, 0.55, 0.2)) == "panel5"  # beside it
    # Two scenes with the same regions are similar (Pi holds) and differ by position, not by yaw alone.
    by_layout: dict[tuple[str, ...], list] = {}
    for spec in specs:
        by_layout.setdefault(tuple(family.region_of(c, spec.objects[c].position) for c in family.objects),
                             []).append(spec)
    assert len(by_layout) == 24  # 4 x 3 x 2 ways to put three cubes in three of four regions
    pairs = [(a, b) for same in by_layout.values() for a, b in zip(same, same[1:], strict=False)]
    assert pairs and all(point_mapping(family, a, b).similar for a, b in pairs)
    assert min(displacement(a, b) for a, b in pairs) > 0.01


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


def test_move_ropes_walls_range_lower_under_mecobench_and_the_rest_of_the_scene_is_rocobenchs() -> None:
    rope = load("move_rope")
    mecobench = [rope.sample(seed) for seed in range(200)]
    rocobench = [rope.draw(seed, "rocobench") for seed in range(200)]
    heights = [s.obstacles["obstacle_wall"].position[2] for s in mecobench]
    assert WALL_Z[0] <= min(heights) < 0.17 and 0.32 < max(heights) <= WALL_Z[1]
    assert all(0.20 <= s.obstacles["obstacle_wall"].position[2] <= 0.30 for s in rocobench)
    for m, r in zip(mecobench, rocobench, strict=True):  # the rope, its push and the wall's x and yaw: the facts'
        assert (m.objects, m.params, m.obstacles["obstacle_wall"].yaw) == (r.objects, r.params,
                                                                           r.obstacles["obstacle_wall"].yaw)
