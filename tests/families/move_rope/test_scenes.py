"""Move Rope's MeCoBench scenes: RoCoBench's, with the wall's height drawn from a wider range."""

from __future__ import annotations

from sim.families import load
from sim.families.move_rope.layout import WALL_Z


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
