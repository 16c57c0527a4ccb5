"""Arrange Cabinet in the twin: a closed door blocks the mug, an opened door turned on its hinge by the gripper
that holds it, the task rules with RoCoBench's messages, the scene's two regions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.families.arrange_cabinet.layout import DOORS, OPEN_BEYOND
from sim.plan import WAIT, Action, Step
from sim.seeds import Seeds
from sim.step_planning import plan_step

FAMILY = "arrange_cabinet"


def _step(**actions: Action) -> Step:
    return Step({a: actions.get(a, Action(WAIT)) for a in ("Alice", "Bob", "Chad")})


def test_a_pick_of_the_mug_behind_the_closed_doors_fails_and_names_a_door(cell_of) -> None:
    cell = cell_of(FAMILY)
    cell.reset(cell.family.sample(4))
    step = _step(Chad=Action("PICK", "mug", "mug_coaster"))
    assert cell.family.rule_violations(cell.twin.state(), step) == []
    plan = plan_step(cell.twin, cell.checker, step, np.random.default_rng(0))
    assert not plan.ok and plan.reasons[0].kind == "collision", plan.reasons
    assert f"Chad-{DOORS[1]}" in plan.reasons[0].message


def test_opened_doors_turn_on_their_hinges_with_the_grippers_on_the_arc(cell_of) -> None:
    """PICK both handles, OPEN both: in physics each door ends past the facts' "open", its handle still in the
    gripper; in the planned trajectory each gripper keeps its distance from the hinge axis (it moves on the arc)."""
    cell = cell_of(FAMILY)
    family = cell.family
    cell.reset(family.sample(5))
    assert cell.run_step(family.expert_step(cell.twin.state()), Seeds(5, step=0)).ok
    state = cell.twin.state()
    assert state.held == {"Alice": DOORS[0], "Bob": DOORS[1], "Chad": None}
    step = family.expert_step(state)
    assert [a.verb for a in step.actions.values()] == ["OPEN", "OPEN", WAIT]
    hinges = {d: state.objects[d].position[:2].copy() for d in DOORS}
    radius = {a: float(np.linalg.norm(state.ee[a][0][:2] - hinges[d])) for d, a in zip(DOORS, ("Alice", "Bob"),
                                                                                         strict=True)}
    outcome = cell.run_step(step, Seeds(5, step=1))
    assert outcome.ok, outcome.reasons
    traj = outcome.step.trajectory
    checker = cell.checker
    for q in traj.q[:: max(1, len(traj.q) // 40)]:
        checker.set_configuration(q, {})
        for door, agent in zip(DOORS, ("Alice", "Bob"), strict=True):
            p = checker.data.site_xpos[cell.twin.robots[agent].ee_site][:2]
            assert abs(np.linalg.norm(p - hinges[door]) - radius[agent]) < 0.006
    after = cell.twin.state()
    for door, agent in zip(DOORS, ("Alice", "Bob"), strict=True):
        assert abs(after.objects[door].angle) > OPEN_BEYOND
        assert math.dist(after.ee[agent][0], family.grasp_point(after, agent, door)) < 0.015
        assert after.held[agent] == door


def test_task_rules_speak_robocobench_messages(cell_of) -> None:
    cell = cell_of(FAMILY)
    family = cell.family
    cell.reset(family.sample(0))
    state = cell.twin.state()

    def msgs(**actions: Action) -> list[str]:
        return family.rule_violations(state, _step(**actions))

    assert msgs(Chad=Action("PICK", DOORS[1])) == ["Chad cannot reach door"]
    assert msgs(Chad=Action("OPEN", "right_door")) == ["Chad cannot reach door"]
    assert msgs(Alice=Action("PICK", "mug")) == ["Alice's ACTION must contain both PICK and PLACE"]
    assert msgs() == ["At least one robot should be acting, you can't all WAIT."]
    assert msgs(Bob=Action("OPEN", DOORS[1])) == [f"Bob is not holding {DOORS[1]}, it must first PICK it."]
    assert "Only left_door and right_door can be opened" in msgs(Bob=Action("OPEN", "mug"))[0]
    assert msgs(Alice=Action("PICK", DOORS[0]), Bob=Action("PICK", "right_door")) == []


def test_held_handles_stay_held_through_open_and_wait(cell_of) -> None:
    family = cell_of(FAMILY).family
    held = family.held_after(_step(Alice=Action("PICK", DOORS[0]), Bob=Action("PICK", DOORS[1])), {})
    held = family.held_after(_step(Alice=Action("OPEN", DOORS[0]), Bob=Action("OPEN", DOORS[1])), held)
    held = family.held_after(_step(Chad=Action("PICK", "mug", "mug_coaster")), held)
    assert held == {"Alice": DOORS[0], "Bob": DOORS[1]}


@pytest.mark.parametrize("seed", [0, 11, 23])
def test_sampled_items_lie_in_the_cabinet_region_and_coasters_in_the_table_region(seed: int, cell_of) -> None:
    family = cell_of(FAMILY).family
    task = family.sample(seed)
    z = task.obstacles["cabinet"].position[2]
    assert 0.47 <= z <= 0.70 and 0.45 * math.pi <= task.obstacles["cabinet"].yaw <= 0.55 * math.pi
    assert {family.region_of(i, p.position) for i, p in task.objects.items()} == {"cabinet"}
    assert family.region_of("mug", (0.3, 0.35, 0.22)) == "table"
    assert family.s_base(task) == 4
