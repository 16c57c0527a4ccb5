"""Move Rope through the engine: alpha with the rope held by two robots and the wall as a task obstacle; a wall
moved onto the cached path is not served by reuse, a wall moved off it is, and what is served succeeds."""

from __future__ import annotations

import random

import numpy as np
import pytest

from sim.step_planning import plan_step
from sim.task import ObjectPose, TaskSpec
from tests.worker.rig import expert_reference
from worker.engine.scenarios import scenario
from worker.engine.similarity import reuse_ratio
from worker.engine.store import InMemoryStore
from worker.engine.task_model import CachedTask
from worker.standin.mistakes import early_release, lone_actor, wall_collision

FAMILY = "move_rope"


def _wall_moved(spec: TaskSpec, dx: float = 0.0, z: float | None = None) -> TaskSpec:
    wall = spec.obstacles["obstacle_wall"]
    x, y, z0 = wall.position
    pose = ObjectPose((x + dx, y, z0 if z is None else z), wall.yaw)
    return TaskSpec(spec.family, spec.objects, {"obstacle_wall": pose}, spec.constraints, spec.seed)


@pytest.fixture(scope="module")
def reference(cells) -> CachedTask:
    return expert_reference(cells, FAMILY, 0)


def test_alpha_keeps_a_wall_moved_off_the_path_and_drops_for_one_moved_onto_it(rig, reference) -> None:
    cell = rig.cell(FAMILY)
    cell.reset(reference.spec)
    same = reuse_ratio(cell, reference, reference.spec)
    assert same.similar and same.score > 0.95 and len(same.alphas) == 4  # PICK and PUT of both robots
    aside = _wall_moved(reference.spec, dx=-0.1)
    cell.reset(aside)
    assert reuse_ratio(cell, reference, aside).similar
    # Raised to 0.36: the wall's top (0.44) comes within the hands' 10 cm of the carry (its top 0.37 + 0.12): the
    # PUTs are cut there.
    onto = _wall_moved(reference.spec, z=0.36)
    cell.reset(onto)
    blocked = reuse_ratio(cell, reference, onto)
    assert not blocked.similar and blocked.score < cell.family.memo.tau
    assert min(blocked.alphas[:2]) > 0.95 and max(blocked.alphas[2:]) < 0.5  # the PICKs stay, the PUTs do not


def test_a_wall_moved_onto_the_cached_path_is_replanned_and_the_plan_succeeds(rig, reference) -> None:
    rig.store.add(reference)
    rig.store.refresh(FAMILY, 40)
    solution = rig.solve(_wall_moved(reference.spec, z=0.36), seed=1)
    assert solution.source == "llm" and solution.reference_task is None  # alpha below tau: no reuse
    assert solution.success, solution.error
    cell = rig.cell(FAMILY)
    assert cell.family.success(cell.twin.state())
    put = solution.plan.steps[-1]
    assert all(max(p[2] for p in a.path) >= 0.44 + 0.1 for a in put.actions.values())  # over the raised wall


def test_a_dissimilar_rope_task_is_drawn_and_stands_a_higher_wall(rig, cells) -> None:  # noqa: ANN001
    """MeCoBench's S3 exists for the rope: a sampled wall higher than the cached one cuts the cached carry paths."""
    cell = rig.cell(FAMILY)
    low = expert_reference(cells, FAMILY, 3)  # a wall 0.105 high: most sampled walls stand higher
    store = InMemoryStore()
    store.add(low)
    store.refresh(FAMILY, 40)
    s3 = scenario(cell, store, "dissimilar", 5)
    assert s3.reference == low.id and s3.score is not None and s3.score < cell.family.memo.tau
    assert s3.spec == cell.family.sample(s3.spec.seed)  # a draw of the sampler, not a made-up scene
    wall, cached = (t.obstacles["obstacle_wall"].position[2] for t in (s3.spec, low.spec))
    assert wall > cached + 0.02
    cell.reset(s3.spec)
    assert reuse_ratio(cell, low, s3.spec).score <= s3.score + 1e-9  # the search may stop at a bound above alpha


def test_a_wall_moved_off_the_cached_path_is_served_by_the_splanner(rig, reference) -> None:
    rig.store.add(reference)
    rig.store.refresh(FAMILY, 40)
    solution = rig.solve(_wall_moved(reference.spec, dx=-0.1), seed=2)
    assert (solution.source, solution.reference_task) == ("s_planner", reference.id)
    assert solution.success and solution.metrics.llm_calls == 0


def test_the_standins_rope_mistakes_are_each_caught_before_anything_moves(rig) -> None:
    """A PATH through the wall, one robot acting alone, an end released too early: validation names each."""
    cell = rig.cell(FAMILY)
    family = cell.family
    cell.reset(family.sample(3))
    state = cell.twin.state()
    pick = family.expert_step(state)
    rng = random.Random(0)
    alone = lone_actor(family, state, pick, rng)
    early = early_release(family, state, pick, rng)
    assert any("ACTION is not supported" in m for m in family.rule_violations(state, alone.step))
    assert any("is not in contact" in m for m in family.rule_violations(state, early.step))
    wall = wall_collision(family, state, pick, rng)
    assert family.rule_violations(state, wall.step) == []
    plan = plan_step(cell.twin, cell.checker, wall.step, np.random.default_rng(0))
    # The point in the wall is a collision, or, this far off the path, first an uneven PATH.
    assert not plan.ok and plan.reasons[0].kind in ("collision", "path"), [r.message for r in plan.reasons]
    assert "obstacle_wall" in plan.reasons[0].message or "evenly spaced" in plan.reasons[0].message


def test_a_solved_ropes_returned_spec_is_its_scene_and_its_poses_alone_are_not(rig, cells) -> None:  # noqa: ANN001
    """Posted again as the task returned it (poses and push, no seed), a solved Move Rope task is the identical
    task; its poses alone leave the push to the default, another rope shape, which is never served as identical."""
    solved = expert_reference(cells, FAMILY, 16)
    rig.store.add(solved)
    rig.store.refresh(FAMILY, 40)
    raw = solved.spec.to_dict()
    raw.pop("scene_seed")
    again = rig.solve(TaskSpec.from_dict(raw), seed=16)
    assert (again.source, again.reference_task, again.success) == ("identical", solved.id, True)
    raw.pop("params")
    bare = rig.solve(TaskSpec.from_dict(raw), seed=16)
    assert bare.source != "identical"
    assert bare.success == rig.cell(FAMILY).family.success(rig.cell(FAMILY).twin.state())
