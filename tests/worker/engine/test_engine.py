"""The MeCo engine end to end in-process, against the stand-in over real HTTP: a miss is planned by the LLM
and cached; a similar task is planned by the S-Planner without LLM calls; a broken reference is never served
as a success; continuous planning keeps the steps done and tells the LLM where it failed."""

from __future__ import annotations

import numpy as np
import pytest

from sim.families import load
from sim.plan import Action, Plan, Step
from sim.seeds import Seeds
from sim.task import ObjectPose, TaskSpec
from tests.worker.rig import Rig, Unhelpful
from worker.engine.engine import Engine
from worker.engine.scenarios import NoScenario, _perturb, scenario
from worker.engine.similarity import point_mapping
from worker.engine.store import InMemoryStore
from worker.engine.task_model import CachedTask, signature
from worker.llm.client import ChatClient
from worker.standin.config import LATENCY_FIXED_S, LATENCY_PER_TOKEN_S
from worker.standin.server import start_in_thread


class Recording:
    """The real client, keeping every prompt it sent."""

    def __init__(self, client: ChatClient) -> None:
        self.client, self.prompts = client, []

    def chat(self, messages, max_tokens, temperature=0.0):
        self.prompts.append("\n".join(m["content"] for m in messages))
        return self.client.chat(messages, max_tokens, temperature)


@pytest.fixture
def engine(standin, cells):
    eng = Engine(Recording(ChatClient(standin, "meco-standin")), "central")
    eng.cells = cells
    return Rig(eng, InMemoryStore())


def _expert_reference(engine: Rig, family: str, seed: int) -> CachedTask:
    cell = engine.cell(family)
    spec = cell.family.sample(seed)
    outcome = cell.run_expert(spec, seed)
    assert outcome.success
    return CachedTask(family, spec, outcome.plan, len(outcome.plan.steps), signature(cell.family, spec))


def test_a_miss_goes_to_the_llm_and_a_similar_task_then_needs_no_llm(engine) -> None:
    family = engine.cell("sort_cubes").family
    first = engine.solve(family.sample(4), seed=4)
    assert first.success and first.source == "llm" and first.metrics.llm_calls > 0
    assert first.admission.admitted
    cached = engine.store.cache_table("sort_cubes")
    assert len(cached) == 1 and cached[0].frequency == 0
    similar = _perturb(family.sample(4), np.random.default_rng(1), 1.0)
    second = engine.solve(similar, seed=5)
    assert second.source in ("s_planner", "s_planner+llm")
    assert second.reference_task == cached[0].id
    assert engine.store.get(cached[0].id).frequency == 1
    if second.source != "s_planner+llm":
        assert second.metrics.llm_calls == 0 and second.metrics.prompt_tokens == 0
    assert second.success == family.success(engine.cell("sort_cubes").twin.state())


def _nudged(spec: TaskSpec) -> TaskSpec:
    """The same scene with one object 1 mm off: similar, but not the identical task (which is served as cached)."""
    name, pose = sorted(spec.objects.items())[0]
    x, y, z = pose.position
    return TaskSpec(spec.family, {**spec.objects, name: ObjectPose((x + 0.001, y, z), pose.yaw)})


def test_the_identical_task_is_served_from_the_cache_without_replanning(engine) -> None:
    ref = _expert_reference(engine, "sort_cubes", 3)
    engine.store.add(ref)
    engine.store.refresh("sort_cubes", 50)
    solution = engine.solve(TaskSpec.from_dict(ref.spec.to_dict()), seed=2)
    assert (solution.source, solution.reference_task, solution.success) == ("identical", ref.id, True)
    assert solution.metrics.sim_time_s == 0 and solution.metrics.llm_calls == 0
    assert [s.lines() for s in solution.plan.steps] == [s.lines() for s in ref.plan.steps]
    assert engine.store.get(ref.id).frequency == 1 and not solution.admission.admitted
    assert len(engine.store.global_table("sort_cubes")) == 1


def test_a_broken_reference_is_never_served_as_a_success(engine) -> None:
    ref = _expert_reference(engine, "sort_cubes", 0)
    # Corrupt the reference's first step: a cube onto another cube's plate breaks a task rule.
    first = ref.plan.steps[0]
    agent = next(a for a, act in first.actions.items() if act.verb == "PICK")
    bad = Action("PICK", first.actions[agent].obj, "panel4" if first.actions[agent].obj != "pink_polygon"
                 else "panel2")
    broken = Plan([Step({**first.actions, agent: bad}, trajectory=first.trajectory)] + ref.plan.steps[1:])
    engine.store.add(CachedTask("sort_cubes", ref.spec, broken, ref.steps, ref.signature, id="broken"))
    engine.store.set_cache_ids("sort_cubes", ["broken"])
    solution = engine.solve(_nudged(ref.spec), seed=0)
    assert solution.reference_task == "broken"
    assert solution.source == "s_planner+llm"  # the S-Planner failed at once, the LLM took over
    assert "can only be placed on" in solution.splanner_failure
    assert all(s.actions[agent] != bad for s in solution.plan.steps)
    cell = engine.cell("sort_cubes")
    assert solution.success == cell.family.success(cell.twin.state())


def broken_at_step_two(ref: CachedTask) -> CachedTask:
    """A Sort reference whose second step puts a cube on another cube's panel, which a task rule forbids."""
    steps = ref.plan.steps
    second = steps[1]
    agent = next(a for a, act in second.actions.items() if act.verb == "PICK")
    bad = Action("PICK", second.actions[agent].obj, "panel6" if second.actions[agent].obj != "yellow_trapezoid"
                 else "panel2")
    broken = Plan([steps[0], Step({**second.actions, agent: bad}, trajectory=second.trajectory)] + steps[2:])
    return CachedTask("sort_cubes", ref.spec, broken, ref.steps, ref.signature, id="broken2")


def test_continuous_planning_keeps_done_steps_and_prompts_from_the_failed_state(engine) -> None:
    ref = _expert_reference(engine, "sort_cubes", 4)
    steps = ref.plan.steps
    engine.store.add(broken_at_step_two(ref))
    engine.store.set_cache_ids("sort_cubes", ["broken2"])
    engine.client.prompts.clear()
    solution = engine.solve(_nudged(ref.spec), seed=1)
    assert solution.source == "s_planner+llm"
    assert solution.plan.steps[0].lines() == steps[0].lines()  # the step the S-Planner did stays done
    first_prompt = engine.client.prompts[0]
    for line in steps[0].lines():
        assert line.split("NAME ")[1].split(" ACTION")[0] in first_prompt
    assert steps[0].lines()[0].split("ACTION ")[1] in first_prompt or "WAIT" in first_prompt
    assert "but not on" in first_prompt  # the failed step's reason (the task text says "can only be placed on")
    # The scene in the prompt is the twin's state after step 1, not the initial one.
    cell = engine.cell("sort_cubes")
    cell.reset(_nudged(ref.spec))
    cell.run_step(Step(dict(steps[0].actions)), Seeds(0))
    assert cell.family.describe(cell.twin.state()).split("\n", 1)[1] in first_prompt


def test_a_failed_reuse_credits_its_reference_nothing(cells) -> None:
    """The S-Planner runs out of reference steps and the LLM cannot continue: the task fails, and the reference's
    frequency stays where it was (it is credited only for a reuse that served a valid plan)."""
    rig = Rig(Engine(Unhelpful(), "central", llm_budget_s=5.0), InMemoryStore())
    rig.engine.cells = cells
    ref = _expert_reference(rig, "sort_cubes", 4)
    short = CachedTask("sort_cubes", ref.spec, Plan(ref.plan.steps[:1]), 1, ref.signature, id="short")
    rig.store.add(short)
    rig.store.set_cache_ids("sort_cubes", ["short"])
    solution = rig.solve(_nudged(ref.spec), seed=1)
    assert (solution.source, solution.reference_task, solution.success) == ("s_planner+llm", "short", False)
    assert solution.metrics.llm_calls > 0
    assert rig.store.get("short").frequency == 0


def test_plain_planning_never_touches_the_cache(engine) -> None:
    family = engine.cell("sort_cubes").family
    solution = engine.solve(family.sample(6), memoize=False, seed=6)
    assert solution.source == "llm" and solution.admission is None
    assert engine.store.global_table("sort_cubes") == []


def test_scenarios_are_reproducible_and_keep_their_promise(engine) -> None:
    cell = engine.cell("sort_cubes")
    family = cell.family
    ref = _expert_reference(engine, "sort_cubes", 3)
    engine.store.add(ref)
    engine.store.set_cache_ids("sort_cubes", [ref.id])
    similar = scenario(cell, engine.store, "similar", 3)
    assert similar == scenario(cell, engine.store, "S2", 3)
    assert similar.spec == family.sample(similar.spec.seed), "S2 is a draw of the sampler, not a perturbed copy"
    assert point_mapping(family, ref.spec, similar.spec).similar and similar.reference == ref.id
    assert similar.score is not None and "region" in similar.verdict
    near = scenario(cell, engine.store, "near", 3)
    assert point_mapping(family, ref.spec, near.spec).similar and near.spec != ref.spec
    assert near.spec.seed == ref.spec.seed and near.spec != family.sample(ref.spec.seed)
    dissimilar = scenario(cell, engine.store, "dissimilar", 3)
    assert not point_mapping(family, ref.spec, dissimilar.spec).similar
    assert dissimilar.verdict.startswith("nothing similar") and dissimilar.reference == ref.id
    assert scenario(cell, engine.store, "random", 3).spec == family.sample(3)
    # S2 and S3 never draw a seed's own scene, S1's task of that seed: a deployed run admits S1's tasks, and a
    # copy of one in S2 or S3 would be served as identical
    for seed in range(4):
        s1 = scenario(cell, engine.store, "random", seed).spec
        assert all(scenario(cell, engine.store, mode, seed).spec != s1 for mode in ("similar", "dissimilar"))
    with pytest.raises(NoScenario):
        scenario(cell, engine.store, "similar", 3, draws=0)


def test_modelled_llm_latency_is_planning_time(cells) -> None:
    """With the stand-in's latency model on, every call's modelled latency is LLM time and planning time."""
    url, stop = start_in_thread(seed=0, quiet=True, error_rate=0.0, fix_rate=1.0, latency="model")
    try:
        eng = Engine(ChatClient(url, "meco-standin"), "central")
        eng.cells = cells
        sol = Rig(eng, InMemoryStore()).solve(load("sort_cubes").sample(6), memoize=False, seed=6)
    finally:
        stop()
    m = sol.metrics
    assert sol.success and m.llm_calls > 0
    floor = m.llm_calls * LATENCY_FIXED_S + m.completion_tokens * LATENCY_PER_TOKEN_S
    assert m.modelled_llm_time_s == pytest.approx(floor, rel=1e-3)
    assert m.llm_time_s >= m.modelled_llm_time_s and m.planning_time_s >= m.modelled_llm_time_s
