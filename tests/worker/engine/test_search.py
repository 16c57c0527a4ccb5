"""The search as a user sees it: a reference the S-Planner cannot carry hands over to the next similar one,
a miss says which cached tasks it tested and why they differ, a read-only run changes no frequency, and the
alpha bound never skips the best reference."""

from __future__ import annotations

import numpy as np

from sim.plan import Action, Plan, Step
from sim.task import ObjectPose, TaskSpec
from tests.worker.rig import Rig
from worker.engine.ranking import rank
from worker.engine.similarity import probe, reuse_ratio, upper_bounds
from worker.engine.task_model import CachedTask
from worker.engine.traces import TraceCache


def _moved(spec: TaskSpec, name: str, dx: float) -> TaskSpec:
    p = spec.objects[name]
    return TaskSpec(spec.family, {**spec.objects, name: ObjectPose((p.position[0] + dx, *p.position[1:]), p.yaw)},
                    spec.obstacles, spec.constraints)


def _solved(rig: Rig, spec: TaskSpec, seed: int, task_id: str) -> CachedTask:
    cell = rig.cell(spec.family)
    outcome = cell.run_expert(spec, seed)
    assert outcome.success
    return CachedTask(spec.family, spec, outcome.plan, len(outcome.plan.steps), "", id=task_id)


def _broken_at(ref: CachedTask, j: int, task_id: str) -> CachedTask:
    """The reference with step j's PICK sent to a panel the task rules forbid (the S-Planner fails there)."""
    step = ref.plan.steps[j]
    agent = next(a for a, act in step.actions.items() if act.verb == "PICK")
    obj = step.actions[agent].obj
    bad = Action("PICK", obj, "panel4" if obj != "pink_polygon" else "panel2")
    steps = list(ref.plan.steps)
    steps[j] = Step({**step.actions, agent: bad}, trajectory=step.trajectory)
    return CachedTask(ref.family, ref.spec, Plan(steps), ref.steps, "", id=task_id)


def _cache(rig: Rig, *tasks: CachedTask) -> None:
    for t in tasks:
        rig.store.add(t)
    rig.store.set_cache_ids(tasks[0].family, [t.id for t in tasks])


def test_a_reference_the_splanner_cannot_carry_hands_over_to_the_next_without_an_llm_call(rig) -> None:
    family = rig.cell("sort_cubes").family
    spec = family.sample(0)
    good = _solved(rig, _moved(spec, sorted(spec.objects)[0], 0.004), 0, "good")
    broken = _broken_at(_solved(rig, spec, 0, "ref"), 0, "broken")
    _cache(rig, good, broken)
    task = _moved(spec, sorted(spec.objects)[0], 0.001)  # nearer to the broken one: it is tried first
    solution = rig.solve(task, seed=0)
    assert (solution.source, solution.reference_task, solution.success) == ("s_planner", "good", True)
    assert solution.metrics.llm_calls == 0
    attempts = solution.search["attempts"]
    assert [a["id"] for a in attempts] == ["broken", "good"]
    assert "failed at reference step 1" in attempts[0]["outcome"] and attempts[1]["outcome"] == "carried the task"
    assert rig.store.get("good").frequency == 1 and rig.store.get("broken").frequency == 0


def test_when_no_reference_carries_the_task_the_llm_goes_on_from_the_one_that_got_furthest(rig) -> None:
    family = rig.cell("sort_cubes").family
    spec = family.sample(4)
    ref = _solved(rig, spec, 4, "ref")
    early = _broken_at(ref, 0, "early")
    late = _broken_at(ref, 1, "late")
    _cache(rig, early, late)
    rig.engine.more_references = 1
    solution = rig.solve(_moved(spec, sorted(spec.objects)[0], 0.001), seed=4)
    assert solution.source == "s_planner+llm" and solution.reference_task == "late"
    assert solution.plan.steps[0].lines() == ref.plan.steps[0].lines()  # the step "late" carried stays done
    assert [a["id"] for a in solution.search["attempts"]] == ["early", "late"]
    cell = rig.cell("sort_cubes")
    assert solution.success == family.success(cell.twin.state())


def test_a_miss_lists_the_cached_tasks_it_tested_and_why_they_differ(rig) -> None:
    family = rig.cell("sort_cubes").family
    spec = family.sample(5)
    ref = _solved(rig, spec, 5, "ref")
    _cache(rig, ref)
    cube = sorted(spec.objects)[0]
    far = _moved(spec, cube, 0.7 if spec.objects[cube].position[0] < 0 else -0.7)  # across a plate
    assert family.region_of(cube, far.objects[cube].position) != family.region_of(cube, spec.objects[cube].position)
    solution = rig.solve(far, seed=5, admit_result=False)
    assert solution.source == "llm" and solution.reference_task is None
    record = solution.search
    assert record["used"] is None and record["candidates"][0]["id"] == "ref"
    assert record["candidates"][0]["reason"] == f"region of {cube} differs" and record["near_miss"]
    assert record["summary"] == f"miss: nearest ref: region of {cube} differs"


def test_a_read_only_run_changes_no_frequency(rig) -> None:
    family = rig.cell("sort_cubes").family
    spec = family.sample(3)
    ref = _solved(rig, spec, 3, "ref")
    _cache(rig, ref)
    near = _moved(spec, sorted(spec.objects)[0], 0.002)
    assert rig.solve(near, seed=3, admit_result=False).reference_task == "ref"
    assert rig.solve(TaskSpec.from_dict(spec.to_dict()), seed=3, admit_result=False).source == "identical"
    assert rig.store.get("ref").frequency == 0
    rig.solve(near, seed=3)
    assert rig.store.get("ref").frequency == 1


def test_alpha_never_exceeds_its_bound_and_the_bounded_search_finds_the_true_best(cell_of) -> None:
    cell = cell_of("pack_grocery")
    family = cell.family
    refs = []
    for seed in range(4):
        spec = family.sample(seed)
        outcome = cell.run_expert(spec, seed)
        if outcome.success:
            refs.append(CachedTask(family.name, spec, outcome.plan, len(outcome.plan.steps), "", id=f"r{seed}"))
    assert len(refs) >= 3
    rng = np.random.default_rng(0)
    queries = [family.sample(100), family.sample(101)]
    for r in refs[:2]:  # near copies: their own reference should win
        queries.append(TaskSpec(r.spec.family, {n: ObjectPose((p.position[0] + rng.uniform(-0.01, 0.01),
                                                               *p.position[1:]), p.yaw)
                                                for n, p in r.spec.objects.items()}))
    traces = TraceCache()
    hits = tightened = 0
    for query in queries:
        cell.reset(query)
        alphas = {r.id: reuse_ratio(cell, r, query, traces).score for r in refs}
        state = cell.twin.state()
        for r in refs:
            bound = upper_bounds(cell, [r], traces, state)[0]
            assert bound.score >= alphas[r.id] - 1e-12
            tighter = probe(cell, r, traces, state, bound, 0.0).score
            assert bound.score >= tighter >= alphas[r.id] - 1e-12
            tightened += tighter < bound.score
        ranking = rank(cell, refs, query, 1, traces)
        similar = {i: a for i, a in alphas.items() if a >= family.memo.tau}
        best = ranking.best.task.id if ranking.best else None
        assert best == (max(similar, key=similar.get) if similar else None)
        hits += best is not None
    assert hits >= 2  # the near copies are found
    assert tightened > 0  # a carried object that starts out in another one
