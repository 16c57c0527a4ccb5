"""Sweep Floor through the engine: one region, so Pi holds between any two sampled scenes and a cached plan
serves a new one; a scene with a cube already in the bin lies outside the region and is not similar."""

from __future__ import annotations

import pytest

from sim.families.sweep_floor.layout import BIN_BOTTOM, CUBE_HALF
from sim.task import ObjectPose, TaskSpec
from tests.worker.rig import expert_reference
from worker.engine.similarity import point_mapping
from worker.engine.task_model import CachedTask

FAMILY = "sweep_floor"


@pytest.fixture(scope="module")
def reference(cells) -> CachedTask:
    return expert_reference(cells, FAMILY, 2)


def _in_bin(spec: TaskSpec, cube: str) -> TaskSpec:
    objects = dict(spec.objects)
    x, y, z = BIN_BOTTOM
    objects[cube] = ObjectPose((x, y, z + 0.04 + CUBE_HALF), objects[cube].yaw)
    return TaskSpec(spec.family, objects, seed=spec.seed)


def test_pi_holds_between_sampled_scenes_and_not_for_a_cube_in_the_bin(cell_of) -> None:
    family = cell_of(FAMILY).family
    ref = family.sample(0)
    assert all(point_mapping(family, ref, family.sample(s)).similar for s in range(1, 20))
    verdict = point_mapping(family, ref, _in_bin(ref, "green_cube"))
    assert not verdict.similar and "green_cube moved from table to trash_bin" in verdict.reason


def test_a_similar_scene_is_served_from_the_cache_and_a_dissimilar_one_is_not(rig, reference) -> None:
    rig.store.add(reference)
    rig.store.refresh(FAMILY, rig.cell(FAMILY).family.memo.k)
    other = rig.cell(FAMILY).family.sample(7)
    served = rig.solve(other, seed=3)
    assert served.reference_task == reference.id and served.source.startswith("s_planner")
    assert served.success, served.error
    binned = rig.solve(_in_bin(reference.spec, "red_cube"), seed=4)
    assert binned.reference_task is None and binned.source == "llm"
    assert binned.success, binned.error
    assert len(binned.plan.steps) == 5  # two cubes to sweep, then the dump
