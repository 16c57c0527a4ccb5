"""Make Sandwich through the engine: the recipe is the task constraint C, so a task with another recipe but the very
same poses is never served from the cache (neither as identical nor through the S-Planner), while a task with the
same recipe and every food moved within its panel is."""

from __future__ import annotations

import pytest

from sim.families import load
from sim.task import ObjectPose, TaskSpec
from tests.worker.rig import expert_reference
from worker.engine.similarity import point_mapping
from worker.engine.task_model import CachedTask, context_key, exact_key

FAMILY = "make_sandwich"


def _other_recipe(spec: TaskSpec, options: tuple[str, ...]) -> TaskSpec:
    """The same poses with the next recipe among the options: the same recipe name with its middles reordered
    where there is one (the hardest case: the same foods, another order)."""
    mine = spec.constraints[0]
    name = mine.split(":")[0]
    same_name = [o for o in options if o.split(":")[0] == name and o != mine]
    return TaskSpec(spec.family, dict(spec.objects), dict(spec.obstacles), (same_name[0],), spec.seed)


def _nudged(spec: TaskSpec, d: float = 0.01) -> TaskSpec:
    """Every food moved by d in x and y: each stays on its panel (the jitter is at most 0.025 of 0.05)."""
    objects = {n: ObjectPose((p.position[0] + d, p.position[1] - d, p.position[2]), p.yaw)
               for n, p in spec.objects.items()}
    return TaskSpec(spec.family, objects, dict(spec.obstacles), spec.constraints, spec.seed)


@pytest.fixture(scope="module")
def reference(cells) -> CachedTask:
    return expert_reference(cells, FAMILY, 0)


def test_another_recipe_is_another_context_whatever_the_poses(reference) -> None:
    family = load(FAMILY)
    other = _other_recipe(reference.spec, family.constraint_options)
    assert other.objects == reference.spec.objects and other.constraints != reference.spec.constraints
    assert exact_key(other) != reference.exact_key
    assert context_key(family, other) != reference.context_key
    sim = point_mapping(family, reference.spec, other)
    assert not sim.similar and sim.reason == "different task constraints"
    assert point_mapping(family, reference.spec, _nudged(reference.spec)).similar


def test_a_task_with_another_recipe_and_identical_poses_is_never_served_from_the_cache(rig, reference) -> None:
    rig.store.add(reference)
    rig.store.refresh(FAMILY, 700)
    other = _other_recipe(reference.spec, load(FAMILY).constraint_options)
    solution = rig.solve(other, seed=1)
    assert solution.source == "llm" and solution.reference_task is None, solution.source
    assert solution.success, solution.error
    cell = rig.cell(FAMILY)
    state = cell.twin.state()
    assert state.constraints == other.constraints and cell.family.success(state)
    # The stack is in the other recipe's order, not the cached one's.
    assert [a.obj for s in solution.plan.steps for a in s.actions.values() if a.verb == "PUT"] != \
        [a.obj for s in reference.plan.steps for a in s.actions.values() if a.verb == "PUT"]


def test_the_same_recipe_with_foods_moved_within_their_panels_is_served_by_the_splanner(rig, reference) -> None:
    rig.store.add(reference)
    rig.store.refresh(FAMILY, 700)
    solution = rig.solve(_nudged(reference.spec), seed=2)
    assert (solution.source, solution.reference_task) == ("s_planner", reference.id)
    assert solution.success and solution.metrics.llm_calls == 0
