"""One parameterized test per registered family: seeded scenes, the scene text, the expert in physics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.families import ALL, Family, load
from sim.task import TaskSpec

FAMILIES = sorted(ALL)


@pytest.mark.parametrize("name", FAMILIES)
def test_same_seed_gives_same_scene(name: str) -> None:
    family = load(name)
    assert family.sample(7) == family.sample(7)
    assert family.sample(7) != family.sample(8)
    assert TaskSpec.from_dict(family.sample(7).to_dict()) == family.sample(7)


@pytest.mark.parametrize("name", FAMILIES)
def test_same_seed_gives_same_twin_state(name: str, cell_of) -> None:
    cell = cell_of(name)
    positions = []
    for _ in range(2):
        cell.reset(cell.family.sample(3))
        positions.append(np.concatenate([o.position for o in cell.twin.state().objects.values()]))
    np.testing.assert_array_equal(positions[0], positions[1])


@pytest.mark.parametrize("name", FAMILIES)
def test_sampled_objects_rest_on_supports(name: str, cell_of) -> None:
    """Every object a task places rests on a support; where it was put, unless the family's reset physics moves it
    on purpose (a cable curved by a push)."""
    cell = cell_of(name)
    shaped = type(cell.family).shape_at_reset is not Family.shape_at_reset
    for seed in range(5):
        task = cell.family.sample(seed)
        cell.reset(task)
        state = cell.twin.state()
        for obj, o in state.objects.items():
            if obj not in task.objects and not o.touching:
                continue  # a body without colliders of its own (a cable's end): its cable is checked
            assert o.touching & set(cell.family.support_bodies), (seed, obj, o.touching)
            if not shaped and obj in task.objects:
                assert np.linalg.norm(o.position[:2] - np.array(task.objects[obj].position[:2])) < 0.01


@pytest.mark.parametrize("name", FAMILIES)
def test_cell_steps_a_second_at_home_without_warnings(name: str, cell_of) -> None:
    cell = cell_of(name)
    cell.reset(cell.family.sample(0))
    twin = cell.twin
    for _ in range(500):
        mujoco.mj_step(twin.model, twin.data)
    for w in range(int(mujoco.mjtWarning.mjNWARNING)):
        assert twin.data.warning[w].number == 0, mujoco.mjtWarning(w).name
    assert np.abs(twin.q() - twin.home).max() < 0.01


@pytest.mark.parametrize("name", FAMILIES)
def test_scene_text_names_every_object_and_robot(name: str, cell_of) -> None:
    cell = cell_of(name)
    cell.reset(cell.family.sample(0))
    text = cell.family.describe(cell.twin.state())
    for obj in cell.family.objects:
        assert obj in text
    for agent in cell.family.agents:
        assert agent.name in text


@pytest.mark.parametrize("name", FAMILIES)
@pytest.mark.parametrize("seed", [0, 1])
def test_expert_plan_succeeds_in_physics(name: str, seed: int, cell_of) -> None:
    cell = cell_of(name)
    outcome = cell.run_expert(cell.family.sample(seed), seed)
    assert outcome.success, outcome.reason
    assert not cell.family.success(_fresh_state(cell, seed))  # the task was not solved to begin with
    for step in outcome.plan.steps:
        traj = step.trajectory
        assert traj is not None and traj.q.shape == (len(traj.t), len(cell.twin.joint_names))
        assert np.all(np.diff(traj.t) > 0)
        assert np.all(traj.q >= cell.twin.lo - 1e-9) and np.all(traj.q <= cell.twin.hi + 1e-9)


def _fresh_state(cell, seed):
    cell.reset(cell.family.sample(seed))
    return cell.twin.state()
