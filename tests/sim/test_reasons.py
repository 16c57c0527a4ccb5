"""Each validation reason, produced by a step broken on purpose (RoCoBench facts section 9)."""

from __future__ import annotations

import numpy as np

from sim.families.common import even_path
from sim.families.family import Phase, Target
from sim.families.pack_grocery.layout import item_top
from sim.families.sort_cubes.layout import panel_of
from sim.plan import WAIT, Action, Step
from sim.seeds import Seeds
from sim.step_planning import _phase_goals, plan_step


def _plan(cell, step: Step):
    return plan_step(cell.twin, cell.checker, step, np.random.default_rng(0))


def _sort_cell(cell_of, seed=0):
    cell = cell_of("sort_cubes")
    cell.reset(cell.family.sample(seed))
    return cell


def _panel(cell, cube: str) -> str:
    return panel_of(cell.twin.state(), cube)


def test_expert_step_is_valid(cell_of) -> None:
    cell = _sort_cell(cell_of)
    result = _plan(cell, cell.family.expert_step(cell.twin.state()))
    assert result.ok, [r.text() for r in result.reasons]


def test_picking_from_a_panel_out_of_reach_names_the_robot(cell_of) -> None:
    cell = _sort_cell(cell_of, 3)
    # seed 3: blue_square starts in the region of panel7, which only Chad reaches.
    assert _panel(cell, "blue_square") == "panel7"
    x, y, _ = cell.twin.state().objects["blue_square"].position
    step = Step({"Alice": Action("PICK", "blue_square", "panel3"), "Bob": Action(WAIT), "Chad": Action(WAIT)})
    reasons = _plan(cell, step).reasons
    assert [r.kind for r in reasons] == ["reach"]
    assert f"Out of reach: Alice ({x:.2f}, {y:.2f}" in reasons[0].message


def test_placing_on_another_cubes_plate_breaks_a_rule(cell_of) -> None:
    cell = _sort_cell(cell_of)
    step = Step({"Alice": Action(WAIT), "Bob": Action(WAIT), "Chad": Action("PICK", "yellow_trapezoid", "panel2")})
    reasons = _plan(cell, step).reasons
    assert reasons and reasons[0].kind == "rule"
    assert "yellow_trapezoid cube can only be placed on panel6, panel3, panel5, but not on panel2" in reasons[0].message


def test_all_wait_breaks_a_rule(cell_of) -> None:
    cell = _sort_cell(cell_of)
    reasons = _plan(cell, Step({a.name: Action(WAIT) for a in cell.family.agents})).reasons
    assert [r.kind for r in reasons] == ["rule"] and "can't all WAIT" in reasons[0].message


def _pack_cell(cell_of, seed=0):
    cell = cell_of("pack_grocery")
    cell.reset(cell.family.sample(seed))
    return cell


def _pick_step(cell, alice_item: str, alice_path=None) -> Step:
    state = cell.twin.state()
    top = item_top(state, alice_item)
    goal = (float(top[0]), float(top[1]), float(top[2] - 0.015))
    path = alice_path or even_path(tuple(state.ee["Alice"][0]), goal, 0.5)
    stay = (tuple(float(v) for v in state.ee["Bob"][0]),) * 4
    return Step({"Alice": Action("PICK", alice_item, path=path), "Bob": Action(WAIT, path=stay)})


def test_path_point_out_of_reach(cell_of) -> None:
    cell = _pack_cell(cell_of)
    path = ((0.2, 0.1, 0.5), (0.1, 0.2, 1.2), (0.0, 0.3, 0.5), (-0.05, 0.5, 0.3))
    reasons = _plan(cell, _pick_step(cell, "apple", path)).reasons
    assert [r.kind for r in reasons] == ["reach"]
    assert "Out of reach: Alice (0.10, 0.20, 1.20)" in reasons[0].message


def test_uneven_path_is_reported_with_its_distances(cell_of) -> None:
    cell = _pack_cell(cell_of)
    state = cell.twin.state()
    top = item_top(state, "apple")
    p0 = state.ee["Alice"][0]
    path = (tuple(p0 + [0, 0, 0.01]), tuple(p0 + [0, 0, 0.02]), tuple(p0 + [0, 0, 0.03]),
            (float(top[0]), float(top[1]), 0.45))
    reasons = _plan(cell, _pick_step(cell, "apple", path)).reasons
    assert [r.kind for r in reasons] == ["path"]
    assert "You must make Alice's path more evenly spaced" in reasons[0].message
    assert "too high" in reasons[0].message and "too low" in reasons[0].message


def test_path_through_the_bin_wall_is_a_collision_naming_the_wall(cell_of, monkeypatch) -> None:
    cell = _pack_cell(cell_of)
    monkeypatch.setattr(cell.family, "evenness_threshold", 10.0)  # judge the collision, not the spacing
    state = cell.twin.state()
    top = item_top(state, "apple")
    p0 = tuple(float(v) for v in state.ee["Alice"][0])
    # The second waypoint lies inside the bin's front wall (y 0.29-0.31, z 0.13-0.25).
    path = (p0, (0.45, 0.30, 0.22), (0.2, 0.45, 0.5), (float(top[0]), float(top[1]), 0.45))
    reasons = _plan(cell, _pick_step(cell, "apple", path)).reasons
    assert [r.kind for r in reasons] == ["collision"]
    assert reasons[0].where.startswith("Waypoint Step 2")
    assert "Alice-bin_walls" in reasons[0].message


def test_pick_while_holding_breaks_a_rule(cell_of) -> None:
    cell = _pack_cell(cell_of)
    step = cell.family.expert_step(cell.twin.state())
    outcome = cell.run_step(step, Seeds(0))
    assert outcome.ok
    held = cell.twin.held["Alice"]
    assert held is not None
    other = next(i for i in cell.family.objects if i != held and cell.twin.held["Bob"] != i)
    reasons = _plan(cell, _pick_step(cell, other)).reasons
    assert reasons and reasons[0].kind == "rule"
    assert f"Alice is already holding an object {held}" in reasons[0].message


def test_two_grippers_at_one_point_collide_naming_both_robots(cell_of, monkeypatch) -> None:
    cell = _pack_cell(cell_of)
    monkeypatch.setattr(cell.family, "evenness_threshold", 10.0)
    state = cell.twin.state()
    meet = (0.0, 0.5, 0.45)
    actions = {}
    for agent, item in (("Alice", "apple"), ("Bob", "banana")):
        p0 = tuple(float(v) for v in state.ee[agent][0])
        actions[agent] = Action("PICK", item, path=even_path(p0, meet, 0.5)[:3] + (meet,))
    reasons = _plan(cell, Step(actions)).reasons
    assert [r.kind for r in reasons] == ["collision"]
    assert "Alice-Bob" in reasons[0].message and reasons[0].where.startswith("Waypoint Step 4")


def test_unreachable_pose_inside_the_reach_box_fails_ik(cell_of) -> None:
    cell = _sort_cell(cell_of)
    # Bob's box allows y up to 1.3, but the Panda on the front rail cannot reach 1.3 m across the table.
    allowed = cell.checker.allowed({}, {})
    result = _phase_goals(cell.checker, {"Alice": Phase(), "Bob": Phase(Target((0.0, 1.25, 0.3))), "Chad": Phase()},
                          cell.twin.q(), {}, allowed, np.random.default_rng(0))
    assert not isinstance(result, tuple) and result.kind == "ik"
    assert result.message.startswith("IK failed: on Bob (0.00, 1.25, 0.30)")
