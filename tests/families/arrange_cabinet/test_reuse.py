"""Arrange Cabinet through the engine: Pi with the two regions (inside the cabinet, on the table), a task with
the mug and cup elsewhere in the cabinet served by the S-Planner, and the stand-in's cabinet mistakes caught
before anything moves."""

from __future__ import annotations

import random

import pytest

from sim.families.arrange_cabinet.layout import DOORS
from sim.task import ObjectPose, TaskSpec
from tests.worker.rig import expert_reference
from worker.engine.similarity import point_mapping
from worker.engine.task_model import CachedTask
from worker.standin.mistakes import early_release, forbidden_actor

FAMILY = "arrange_cabinet"


@pytest.fixture(scope="module")
def reference(cells) -> CachedTask:
    return expert_reference(cells, FAMILY, 0)


def test_pi_holds_for_another_cabinet_pose_and_breaks_for_a_mug_on_the_table(cell_of, reference) -> None:
    family = cell_of(FAMILY).family
    other = family.draw(7, "rocobench")  # RoCoBench's layout moves the cabinet; MeCoBench's keeps it
    assert other.obstacles["cabinet"] != reference.spec.obstacles["cabinet"]
    assert point_mapping(family, reference.spec, other).similar
    moved = family.sample(7)  # MeCoBench: the mug and cup elsewhere inside the same cabinet
    assert moved.obstacles == reference.spec.obstacles and moved.objects != reference.spec.objects
    assert point_mapping(family, reference.spec, moved).similar
    objects = dict(other.objects, mug=ObjectPose((0.0, 0.45, 0.215)))
    out = TaskSpec(FAMILY, objects, other.obstacles, seed=None)
    verdict = point_mapping(family, reference.spec, out)
    assert not verdict.similar and "mug moved from cabinet to table" in verdict.reason


def test_a_similar_task_is_served_by_the_splanner_and_succeeds(rig, reference) -> None:
    rig.store.add(reference)
    rig.store.refresh(FAMILY, rig.cell(FAMILY).family.memo.k)
    solution = rig.solve(rig.cell(FAMILY).family.sample(7), seed=3)
    assert (solution.source, solution.reference_task) == ("s_planner", reference.id)
    assert solution.success and solution.metrics.llm_calls == 0


def test_the_standins_cabinet_mistakes_are_each_caught_by_the_rules(cell_of) -> None:
    cell = cell_of(FAMILY)
    family = cell.family
    cell.reset(family.sample(2))
    state = cell.twin.state()
    pick = family.expert_step(state)
    rng = random.Random(0)
    chad = forbidden_actor(family, state, pick, rng)
    assert chad.step.actions["Chad"].obj == DOORS[1]
    assert family.rule_violations(state, chad.step) == ["Chad cannot reach door"]
    early = early_release(family, state, pick, rng)
    assert any("must first PICK it" in m for m in family.rule_violations(state, early.step))
