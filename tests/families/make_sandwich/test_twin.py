"""Make Sandwich: the facts' sampler and recipes, the task checks in RoCoBench's words, "table", the partial views,
the regions of Pi, the humanoid's reach, and a sandwich that stacks in physics and stays stacked."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.families.make_sandwich.layout import BOARD, FOODS, LEFT, PANELS, RECIPES, RIGHT, recipe_of, side_of, table_spot
from sim.geometry import quat_from_yaw
from sim.ik import solve_ik
from sim.plan import WAIT, Action, Step
from sim.runner import Cell
from sim.seeds import Seeds
from worker.llm.prompts import agent_prompt, central_prompt

FAMILY = "make_sandwich"


@pytest.fixture
def cell(cell_of) -> Cell:
    return cell_of(FAMILY)


def test_mecobench_puts_each_food_on_a_random_side_within_its_capacity_and_draws_one_of_four_recipes(
        cell: Cell) -> None:
    """The paper's appendix: eight foods at random on either side (at most six left, eight right), one of the four
    recipes; Pi's classes are the side assignments times the recipes."""
    family = cell.family
    lefts, recipes = set(), set()
    for seed in range(300):
        spec = family.sample(seed)
        recipes.add(spec.constraints[0])
        sides = tuple(family.region_of(f, p.position) for f, p in sorted(spec.objects.items()))
        assert set(sides) <= {"left", "right"} and sides.count("left") <= len(LEFT)
        lefts.add(sides)
        for pose in spec.objects.values():  # on a square of its side, jittered, no two on one square
            panels = LEFT if pose.position[0] < 0 else RIGHT
            assert min(np.hypot(PANELS[p][0] - pose.position[0], PANELS[p][1] - pose.position[1])
                       for p in panels) <= 0.025 * np.sqrt(2) + 1e-9
        assert len({min(PANELS, key=lambda p: np.hypot(PANELS[p][0] - o.position[0], PANELS[p][1] - o.position[1]))
                     for o in spec.objects.values()}) == len(FOODS)
    assert recipes == {f"{name}_sandwich: {', '.join(items)}" for name, items in RECIPES.items()}
    assert len(lefts) > 150  # of the 247 assignments, in 300 draws
    assert {s.count("left") for s in lefts} >= {2, 3, 4, 5, 6}  # not RoCoBench's four a side


def test_rocobench_puts_four_foods_on_each_side_and_draws_a_shuffled_recipe(cell: Cell) -> None:
    family = cell.family
    assert len(family.constraint_options) == 6 + 6 + 6 + 24  # three middles in any order, ham's four
    names, middles = set(), set()
    for seed in range(40):
        spec = family.draw(seed, "rocobench")
        assert spec.constraints[0] in family.constraint_options
        recipe = recipe_of(spec.constraints)
        assert recipe[0] == "bread_slice1" and recipe[-1] == "bread_slice2"
        names.add(spec.constraints[0].split(":")[0])
        middles.add(recipe[1:-1])
        for food, pose in spec.objects.items():  # facts 4.4: bread, bacon, cheese on the left (Dave's) side
            panels = LEFT if FOODS.index(food) < 4 else RIGHT
            assert min(np.hypot(PANELS[p][0] - pose.position[0], PANELS[p][1] - pose.position[1])
                       for p in panels) <= 0.025 * np.sqrt(2) + 1e-9
    assert len(names) == len(RECIPES) and len(middles) > 8


def test_the_task_checks_speak_rocobenchs_messages(cell: Cell) -> None:
    family = cell.family
    cell.reset(family.sample(1))
    state = cell.twin.state()
    recipe = recipe_of(state.constraints)
    first, second = recipe[0], recipe[1]
    held = {**state.held, "Dave": first, "Chad": second}
    holding = type(state)(state.objects, held, state.ee, state.obstacles, state.constraints)
    wrong = Step({"Chad": Action(WAIT), "Dave": Action("PUT", first, second)})
    assert f"recipe says {first} must be put on {BOARD}" in family.rule_violations(holding, wrong)
    both = Step({"Chad": Action("PUT", second, first), "Dave": Action("PUT", first, BOARD)})
    assert "only one robot can PUT at a time" in family.rule_violations(holding, both)
    not_held = Step({"Chad": Action(WAIT), "Dave": Action("PUT", first, BOARD)})
    assert any("is not in contact" in m for m in family.rule_violations(state, not_held))
    assert family.rule_violations(holding, Step({"Chad": Action(WAIT), "Dave": Action("PUT", first, "table")})) == []
    off_recipe = next(f for f in FOODS if f not in recipe)
    stray = Step({"Chad": Action(WAIT), "Dave": Action("PUT", off_recipe, BOARD)})
    assert any("not in the recipe" in m for m in family.rule_violations(state, stray))


def test_a_stacked_food_cannot_be_picked_and_table_is_a_free_panel_on_the_robots_side(cell: Cell) -> None:
    family = cell.family
    spec = family.sample(2)
    cell.reset(spec)
    for k in range(2):  # the first item picked, then put on the board
        assert cell.run_step(family.expert_step(cell.twin.state()), Seeds(2, step=k)).ok
    state = cell.twin.state()
    first = recipe_of(spec.constraints)[0]
    assert BOARD in state.objects[first].touching
    msg = family.rule_violations(state, Step({"Chad": Action(WAIT), "Dave": Action("PICK", first)}))
    assert f"Dave can't PICK {first}, it is already stacked" in msg
    for agent, side in (("Dave", LEFT), ("Chad", RIGHT)):
        x, y, _ = table_spot(state, agent)
        panel = next(p for p in side if PANELS[p] == (x, y))
        assert all(np.hypot(o.position[0] - x, o.position[1] - y) > 0.1 for o in state.objects.values()), panel


def test_each_agent_sees_only_its_side_and_the_standin_still_finds_the_step(cell: Cell) -> None:
    family = cell.family
    cell.reset(family.sample(3))
    state = cell.twin.state()
    full = family.expert_step(state)
    assert all(f"{f} is" in central_prompt(family, state) for f in FOODS)  # Central sees every food
    for agent, hidden_side in (("Dave", "right"), ("Chad", "left")):
        view = family.describe_for(state, agent)
        hidden = [f for f in FOODS if side_of(state, f) == hidden_side]
        assert hidden and not any(f"{f} is" in view for f in hidden)
        assert "on your side" in view and "recipe: " in view
        assert view in agent_prompt(family, state, agent)  # the dialog prompt shows the agent its own view
        got = family.expert_step(family.parse_description(view))
        assert [(a.verb, a.obj, a.target) for a in got.actions.values()] == \
            [(a.verb, a.obj, a.target) for a in full.actions.values()]


def test_regions_are_the_boards_left_the_board_and_its_right(cell: Cell) -> None:
    family = cell.family
    assert family.region_of("ham", (0.61, 0.38, 0.155)) == "right"
    assert family.region_of("ham", (-0.4, 0.6, 0.155)) == "left"
    assert family.region_of("ham", (0.0, 0.55, 0.185)) == BOARD
    assert family.region_of("ham", (0.0, 0.55, 0.24)) == "stack"


def test_the_sandwich_stacks_in_physics_and_stays_stacked(cell: Cell) -> None:
    family = cell.family
    spec = family.sample(5)
    outcome = cell.run_expert(spec, 5)
    assert outcome.success, outcome.reason
    assert len(outcome.plan.steps) == family.s_base(spec)
    puts = [a for s in outcome.plan.steps for a in s.actions.values() if a.verb == "PUT"]
    assert len(puts) == len(recipe_of(spec.constraints))
    assert all(sum(a.verb == "PUT" for a in s.actions.values()) <= 1 for s in outcome.plan.steps)
    twin = cell.twin
    before = twin.state()
    for _ in range(1000):  # two more seconds with nobody touching it
        mujoco.mj_step(twin.model, twin.data)
    after = twin.state()
    assert family.success(after)
    recipe = recipe_of(spec.constraints)
    tops = [after.objects[f].position for f in recipe]
    assert all(b[2] > a[2] for a, b in zip(tops, tops[1:], strict=False))  # each item above the one before
    for f in recipe:
        assert np.linalg.norm(after.objects[f].position - before.objects[f].position) < 0.003
        assert np.hypot(*(after.objects[f].position[:2] - np.array([0.0, 0.55]))) < 0.03


def test_each_robot_reaches_its_panels_and_the_stack_palm_down(cell: Cell) -> None:
    """The humanoid arm's lengths were chosen for this: every jitter corner of Dave's panels at grasp and hover
    height, and the board's stack up to a PUT's hover, collision-free with the tool pointing down; Chad likewise."""
    family = cell.family
    cell.reset(family.sample(0))
    checker = cell.checker
    checker.sync()
    q = cell.twin.q()
    rng = np.random.default_rng(0)
    quats = [quat_from_yaw(k * np.pi / 2) for k in range(4)]
    board = [(0.0, 0.55, z) for z in (0.19, 0.31, 0.43)]
    for agent, panels in (("Dave", LEFT), ("Chad", RIGHT)):
        allowed = checker.allowed(grasping={agent: set(FOODS)})  # the foods lying there: as if grasping them
        points = [(PANELS[p][0] + dx, PANELS[p][1] + dy, z) for p in panels for dx in (-0.025, 0.025)
                  for dy in (-0.025, 0.025) for z in (0.161, 0.281)] + board
        missed = [p for p in points if not solve_ik(checker, agent, np.array(p), quats, q, allowed, rng)]
        assert missed == [], (agent, missed)
