"""Sort Cubes' MeCoBench scenes (the paper's appendix): cubes at random inside the regions, and Pi over seven."""

from __future__ import annotations

from sim.families import load
from sim.families.sort_cubes.layout import PANEL_X, REGION_X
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
