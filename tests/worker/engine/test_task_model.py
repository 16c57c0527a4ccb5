"""The task model's canonical form and signature: what makes two tasks redundant in the cache (paper 3.5)."""

from __future__ import annotations

import dataclasses

from sim.families import load
from sim.plan import Plan
from sim.task import ObjectPose, TaskSpec
from worker.engine.task_model import CachedTask, canonical, signature

SORT, PACK = load("sort_cubes"), load("pack_grocery")


def _shift(spec: TaskSpec, name: str, dx: float, dyaw: float = 0.0) -> TaskSpec:
    x, y, z = spec.objects[name].position
    return dataclasses.replace(spec, objects={**spec.objects, name: ObjectPose((x + dx, y, z),
                                                                              spec.objects[name].yaw + dyaw)})


def test_low_overlap_tasks_with_every_object_in_the_same_region_share_a_signature() -> None:
    spec = SORT.sample(0)
    assert signature(SORT, _shift(spec, "blue_square", 0.05, 1.0)) == signature(SORT, spec)
    # 0.4 m along the line is another panel: another region, another signature.
    assert signature(SORT, _shift(spec, "blue_square", 0.4)) != signature(SORT, spec)
    assert canonical(SORT, spec)["regions"] == {c: SORT.region_of(c, p.position) for c, p in spec.objects.items()}


def test_high_overlap_tasks_share_a_signature_only_on_the_same_grid_cell() -> None:
    spec = PACK.sample(0)
    x = spec.objects["apple"].position[0]
    inside = 0.05 * round(x / 0.05) - x  # from x to the middle of its 5 cm cell, and a little further
    assert signature(PACK, _shift(spec, "apple", inside * 0.5)) == signature(PACK, spec)
    assert signature(PACK, _shift(spec, "apple", 0.06)) != signature(PACK, spec)
    assert signature(PACK, _shift(spec, "apple", 0.0, 0.6)) != signature(PACK, spec)


def test_constraints_and_obstacles_are_part_of_the_signature() -> None:
    spec = SORT.sample(0)
    assert signature(SORT, dataclasses.replace(spec, constraints=("recipe_a",))) != signature(SORT, spec)
    walled = dataclasses.replace(spec, obstacles={"wall": ObjectPose((0.0, 0.5, 0.3))})
    moved = dataclasses.replace(spec, obstacles={"wall": ObjectPose((0.2, 0.5, 0.3))})
    assert len({signature(SORT, spec), signature(SORT, walled), signature(SORT, moved)}) == 3


def test_a_cached_task_round_trips_through_json() -> None:
    spec = PACK.sample(3)
    task = CachedTask("pack_grocery", spec, Plan(), 0,
                      signature(PACK, spec), frequency=4)
    back = CachedTask.from_dict(task.to_dict())
    assert back.to_dict() == task.to_dict() and back.spec == spec
