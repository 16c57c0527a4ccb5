"""Similarity testing: Pi at region boundaries, alpha under obstruction, back checking, key points."""

from __future__ import annotations

import numpy as np
import pytest

from sim.families.sort_cubes.layout import PANEL_X, PLATE_HALF, TARGET_PANELS
from sim.plan import Plan
from sim.task import ObjectPose, TaskSpec
from sim.validate import validate_plan
from worker.engine import splanner
from worker.engine.plans import as_served
from worker.engine.similarity import back_check, point_mapping, reuse_ratio
from worker.engine.splanner import key_points, run_splanner
from worker.engine.task_model import CachedTask, signature


def _moved(spec: TaskSpec, name: str, dx: float = 0.0, dy: float = 0.0) -> TaskSpec:
    objects = dict(spec.objects)
    p = objects[name]
    objects[name] = ObjectPose((p.position[0] + dx, p.position[1] + dy, p.position[2]), p.yaw)
    return TaskSpec(spec.family, objects, spec.obstacles, spec.constraints)


def test_pi_holds_inside_a_region_and_breaks_one_centimetre_across_its_boundary(cell_of) -> None:
    """Sort's regions end 4 cm beyond a plate's edge (MeCoBench: the plates divide the table)."""
    family = cell_of("sort_cubes").family
    ref = family.sample(0)
    cube = "pink_polygon"
    x = ref.objects[cube].position[0]
    panel = family.region_of(cube, ref.objects[cube].position)
    plate = min(TARGET_PANELS, key=lambda p: abs(PANEL_X[p] - x))
    boundary = PANEL_X[plate] + np.sign(x - PANEL_X[plate]) * (PLATE_HALF[0] + 0.04)
    inside = _moved(ref, cube, dx=boundary - x - np.sign(boundary - x) * 0.01)
    across = _moved(ref, cube, dx=boundary - x + np.sign(boundary - x) * 0.01)
    assert point_mapping(family, ref, inside).similar and panel not in TARGET_PANELS
    verdict = point_mapping(family, ref, across)
    assert not verdict.similar and cube in verdict.reason and plate in verdict.reason
    assert point_mapping(family, ref, _moved(ref, cube, dy=0.03)).score < point_mapping(family, ref, ref).score


def test_back_check_trims_overshoot_of_a_pick_and_the_head_of_a_place() -> None:
    x = np.linspace(0.3, -0.8, 12)  # a path moving toward -x
    keep = back_check(x, x_c=-0.25, pick=True)
    assert keep.sum() == np.sum(x >= -0.25) and not keep[-1] and keep[0]
    place = np.linspace(-0.5, 0.5, 11)  # a place moving toward +x, starting behind the current start -0.2
    keep = back_check(place, x_c=-0.2, pick=False)
    assert not keep[0] and keep[-1] and place[keep].min() >= -0.2 - 1e-9


def test_key_points_are_the_peak_and_eta_steps_to_both_ends() -> None:
    z = np.array([0.3, 0.4, 0.5, 0.55, 0.6, 0.58, 0.5, 0.45, 0.4, 0.35, 0.3, 0.25])
    assert key_points(z, eta=0.25) == [1, 4, 7, 10]  # N = 12: step 3 both ways from the peak at 4
    assert key_points(z, eta=0.0) == list(range(12))  # a step of at least 1
    assert key_points(np.array([]), eta=0.25) == []


@pytest.fixture(scope="module")
def pack_reference(cells):
    from sim.families import load
    from sim.runner import Cell

    cell = cells.setdefault("pack_grocery", Cell(load("pack_grocery")))
    spec = cell.family.sample(0)
    outcome = cell.run_expert(spec, 0)
    assert outcome.success
    return CachedTask(cell.family.name, spec, outcome.plan, len(outcome.plan.steps), signature(cell.family, spec))


def test_alpha_is_high_for_the_same_scene_and_drops_when_an_item_blocks_a_reference_path(cell_of, pack_reference):
    cell = cell_of("pack_grocery")
    ref = pack_reference
    cell.reset(ref.spec)
    same = reuse_ratio(cell, ref, ref.spec)
    assert same.similar and same.score > 0.95
    # Hold the soda can in the air on Alice's first reference path, 40 % of the way along it.
    first = ref.plan.steps[0]
    item = next(i for i in ("soda_can", "apple", "bread") if i not in {a.obj for a in first.actions.values()})
    path = first.trajectory.q[first.trajectory.phase_slices()[0]]
    q_mid = path[0] + 0.4 * (path[-1] - path[0]) if len(path) == 2 else path[len(path) * 2 // 5]
    cell.checker.set_configuration(q_mid, {})
    p_ee = cell.checker.data.site_xpos[cell.twin.robots["Alice"].ee_site].copy()
    h = cell.twin.objects[item]
    cell.twin.data.qpos[h.qadr:h.qadr + 3] = p_ee
    verdict = reuse_ratio(cell, ref, ref.spec)
    assert verdict.alphas[0] < same.alphas[0] - 0.2  # Alice's first subtask is cut at the can
    assert verdict.score < same.score


def test_splanner_replays_a_similar_task_without_an_llm(cell_of, pack_reference) -> None:
    cell = cell_of("pack_grocery")
    cell.reset(pack_reference.spec)
    run = run_splanner(cell, pack_reference, 0)
    assert run.failed_at is None, run.failure
    assert cell.family.success(cell.twin.state())
    assert [s.lines() for s in run.steps][0][0].split(" PATH")[0] == \
        pack_reference.plan.steps[0].lines()[0].split(" PATH")[0]


def test_a_step_left_without_key_points_keeps_the_references_path_and_reads_as_served(cell_of, pack_reference,
                                                                                      monkeypatch) -> None:
    """Every key point dropped: the step carries the reference's own PATH (Pack reads no empty one), so the plan the
    S-Planner serves reads back from its public form and validates as it is."""
    monkeypatch.setattr(splanner, "key_points", lambda z, eta: [])
    cell = cell_of("pack_grocery")
    cell.reset(pack_reference.spec)
    run = run_splanner(cell, pack_reference, 0)
    assert run.failed_at is None, run.failure
    assert run.steps[0].actions == pack_reference.plan.steps[0].actions
    assert all(act.path for st in run.steps for act in st.actions.values())
    served = as_served(cell.family, Plan(run.steps))
    assert isinstance(served, Plan), served
    verdict = validate_plan(cell, pack_reference.spec, served)
    assert verdict.ok, verdict.summary()
