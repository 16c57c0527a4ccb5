"""Make Sandwich (RoCoBench task_sandwich; facts section 4): Chad (UR5e + suction, front) and Dave (a humanoid's
right arm, back) stack eight foods lying on 14 panels into the task's recipe on a cutting board. Low overlap: the
point mapping Pi compares each food's region (the paper's three: left of the board, the board, right of it); the
recipe is the task constraint C, so two tasks with different recipes are never similar, whatever their poses.
The scenes are MeCoBench's (each food on a random side, the recipe one of four as listed); RoCoBench's (four foods
a side, the recipe's middle shuffled, facts 4.4) are the sampler variant `rocobench`.

Model choices the facts do not make, measured on seeds 0-29:
- Foods are boxes of the facts' sizes and masses (bread slices 0.294 kg, the thin items 0.084-0.196 kg), friction
  (1, 1, 0.1); the table's friction is the facts' Sandwich value (1, 0.5, 0.0001). Visual meshes become primitives.
- A food is grasped at the centre of its top face (the palm or suction disk on it, 1 mm above) and welded where it
  is (the twin's weld keeps the grasp pose, not the facts' identity relpose); a PUT lets it go DROP m above its
  support's top, so it falls a few millimetres and the stack does not shift (sim check: no shove fault).
- A PUT's descent ends on the support's top face, not the facts' site 0.05 above a food's centre (a weld let go
  4 cm up makes a thin food flip); the hover is the facts' 0.15 above that point, a PICK's 0.10 above the food.
- "table" resolves to the first panel on the robot's side whose centre is more than 0.10 m from every food (facts
  4.5), put with yaw 0.
- The recipe constraint is "<name>_sandwich: item, item, ..."; a task without one makes the first recipe in its
  facts order (the bacon sandwich, middles unshuffled).
- Departure from the facts: the module-level recipe lists are not mutated by the shuffle (facts 14.4): every
  shuffle starts from the facts' order, so a seed gives one recipe in any process.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from sim.families.common import add_free_object, hand_rules, top_grasp_quats
from sim.families.family import AgentSpec, Family, MemoDefaults, Phase, PromptTexts, Target
from sim.families.grammar import Grammar
from sim.families.make_sandwich import scene_text
from sim.families.make_sandwich.foods import (
    BOARD,
    BOARD_CENTRE,
    BOARD_HALF,
    BOARD_SITE,
    BOARD_SUPPORT_RADIUS,
    BOARD_TOP,
    COLOUR,
    DISCS,
    DROP,
    FOODS,
    GRASP_LIFT,
    HALF,
    HOVER_PICK,
    HOVER_PUT,
    JITTER,
    LEFT,
    MASS,
    PANELS,
    RECIPES,
    RIGHT,
    SIDE,
    SYMMETRY,
    TABLE,
    is_stacked,
    recipe_of,
    recipe_options,
    recipe_text,
    side_of,
    stacked_count,
    table_spot,
    top_of,
)
from sim.families.profile import ErrorModel, StandinProfile
from sim.geometry import yaw_from_quat
from sim.plan import WAIT, Action, Point, Step
from sim.scene import TABLE_TOP_Z
from sim.state import SceneState
from sim.task import ObjectPose, TaskSpec


class MakeSandwich(Family):
    name = "make_sandwich"
    overlap = "low"
    agents = (
        AgentSpec("Chad", "ur5e_suction", (-0.1, -0.2, 0.10), (-0.1, -0.2, 0.16), (1.3, 0.7, 1.0)),
        AgentSpec("Dave", "humanoid_arm", (0.2, 1.06, 0.17), (-1.4, 0.3, 0.16), (0.1, 1.5, 1.0)),
    )
    objects = FOODS
    grammar = Grammar(verbs=("PICK", "PUT", WAIT), compound=None)
    # Calibrated with RoCo (Table 1's planner) on MeCoBench's scenes against Table 1's "w/o S-Planner" row
    # (DeepSeek-V3: 0.62). Those scenes are harder than RoCoBench's (5 % need more than the 10 rounds): (0.9, 0.6)
    # with poor plans at 0.1 and silent ones at 0.2 gave plain RoCo 7/30; (0.9, 0.7 or 0.8) with 0.05 and 0.1, 16/30.
    standin = StandinProfile(
        errors=ErrorModel(0.8, 0.8, 0.05, 0.1),
        mistakes=("wrong_target", "unreachable_pick", "early_release", "missing_line"),
        wrong_targets={f: tuple(t for t in (BOARD, *FOODS) if t != f) for f in FOODS},
        early_releases=dict.fromkeys(FOODS, ("PUT", BOARD)), poor=("idle_round", "postponed"),
        silent=("misplaced",), misplacements=dict.fromkeys(FOODS, (TABLE,)))
    support_bodies = (TABLE, BOARD)
    memo = MemoDefaults(k=700)
    constraint_options = recipe_options()
    texts = PromptTexts(
        task_context=(
            "[Task Description]\nTwo robots, Chad and Dave, make a sandwich together on a cutting_board in the "
            "middle of the table, stacking the foods in the order of the recipe, bottom first: the first item goes "
            "on the cutting_board, each next item on the one before it. Chad stands at the front and can only reach "
            "the right side of the table (x > 0) and the cutting_board; Dave stands at the back and can only reach "
            "the left side (x < 0) and the cutting_board. Only one robot can PUT in a round."),
        action_options=(
            "[Action Options]\n1) PICK <food>: pick a food from your side of the table, only when your gripper is "
            "empty; a food already on the cutting_board or on another food can't be picked.\n"
            "2) PUT <food> <target>: put the food you hold on a target: the cutting_board, another food, or table "
            "(a free place on your side).\n3) WAIT: do nothing this round.\n"
            "Only one robot can PUT in a round, and PICK and PUT can't be in one line."),
        output_example=(
            "NAME Chad ACTION PUT bread_slice1 cutting_board\nNAME Dave ACTION PICK tomato"),
        agent_goals={"Chad": "stack the foods on your side into the recipe, with Dave",
                     "Dave": "stack the foods on your side into the recipe, with Chad"},
        agent_note="You can only PICK foods on your side of the table; you see only those, and the cutting_board.",
    )

    def build(self, spec: mujoco.MjSpec) -> None:
        spec.geom("table_top").friction = [1, 0.5, 0.0001]  # facts 1.1: the Sandwich table
        box, cyl = mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_CYLINDER
        board = spec.worldbody.add_body(name=BOARD, pos=list(BOARD_CENTRE))
        board.add_geom(type=box, size=list(BOARD_HALF), rgba=[0.72, 0.52, 0.32, 1], friction=[1, 0.5, 0.0001])
        for panel, (x, y) in PANELS.items():  # the sampling squares: non-colliding, drawn faintly on the table
            p = spec.worldbody.add_body(name=panel, pos=[x, y, TABLE_TOP_Z + 0.0005])
            p.add_geom(type=box, size=[0.05, 0.05, 0.0005], rgba=[0.85, 0.85, 0.85, 0.5], contype=0, conaffinity=0,
                       group=1)
        for i, food in enumerate(FOODS):
            half = list(HALF[food])
            mass = MASS.get(food, 0.144)
            round_food = food in DISCS
            collider = dict(type=box, size=half, mass=mass, friction=[1, 1, 0.1],
                            rgba=[1, 1, 1, 0] if round_food else list(COLOUR[food]), group=3 if round_food else 0)
            visuals = []
            if round_food:
                r, hh, offsets = DISCS[food]
                visuals = [dict(type=cyl, size=[r, hh, 0], pos=list(o), rgba=list(COLOUR[food])) for o in offsets]
            add_free_object(spec, food, [-2.0 + 0.3 * i, -0.8, 0.5], [collider], visuals)

    def sample(self, seed: int) -> TaskSpec:
        """MeCoBench (paper, appendix "Make Sandwich"): each food on a random side, the left holding at most its
        six squares and the right its eight, on a random free square of its side, jittered; one of the four
        recipes as the facts list it (247 side assignments x 4 recipes: the paper's "nearly 1,000" scenarios)."""
        rng = np.random.default_rng(seed)
        left = rng.random(len(FOODS)) < 0.5
        while left.sum() > len(LEFT):  # the 9 of 256 assignments with 7 or 8 foods on the left: draw again
            left = rng.random(len(FOODS)) < 0.5
        lefts = iter(LEFT[i] for i in rng.permutation(len(LEFT)))
        rights = iter(RIGHT[i] for i in rng.permutation(len(RIGHT)))
        panels = [next(lefts) if on_left else next(rights) for on_left in left]
        name = tuple(RECIPES)[int(rng.integers(len(RECIPES)))]
        return TaskSpec(self.name, _on_panels(rng, panels), constraints=(recipe_text(name, RECIPES[name]),),
                        seed=seed)

    def sample_rocobench(self, seed: int) -> TaskSpec:
        """RoCoBench (facts 4.4): 4 of the left squares, then 4 of the right ones; foods in order onto them,
        jittered; then the recipe and a shuffle of its middle items."""
        rng = np.random.default_rng(seed)
        left = [LEFT[i] for i in rng.choice(len(LEFT), 4, replace=False)]
        right = [RIGHT[i] for i in rng.choice(len(RIGHT), 4, replace=False)]
        objects = _on_panels(rng, left + right)
        name = tuple(RECIPES)[int(rng.integers(len(RECIPES)))]
        items = RECIPES[name]
        middle = [items[1:-1][i] for i in rng.permutation(len(items) - 2)]
        recipe = recipe_text(name, (items[0], *middle, items[-1]))
        return TaskSpec(self.name, objects, constraints=(recipe,), seed=seed)

    # ---------------------------------------------------------------------------------------- the scene's facts

    def region_of(self, obj: str, position: Point) -> str:
        """Pi's three regions (paper, appendix): the board's left, the board (the first item's place,
        "cutting_board", or above it, "stack"), its right."""
        x, y, z = position[0], position[1], position[2]
        if abs(x - BOARD_CENTRE[0]) <= BOARD_HALF[0] and abs(y - BOARD_CENTRE[1]) <= BOARD_HALF[1]:
            return BOARD if z < BOARD_TOP + 0.02 else "stack"
        return "left" if x < BOARD_CENTRE[0] else "right"

    def grasp_point(self, state: SceneState, agent: str, obj: str) -> Point:
        o = state.objects[obj]
        return (float(o.position[0]), float(o.position[1]), top_of(o, obj) + GRASP_LIFT)

    def expand(self, state: SceneState, agent: str, action: Action) -> list[Phase]:
        cur = state.ee[agent][1]
        if action.verb == "PICK" and action.obj in FOODS:
            o = state.objects[action.obj]
            quats = top_grasp_quats(yaw_from_quat(o.quat), SYMMETRY[action.obj], cur)
            x, y, z = self.grasp_point(state, agent, action.obj)
            return [Phase(Target((x, y, z + HOVER_PICK), quats)), Phase(Target((x, y, z), quats), grasp=action.obj),
                    Phase(home=True)]
        if action.verb == "PUT" and action.obj in FOODS and action.target in (BOARD, TABLE, *FOODS):
            if action.target == BOARD:
                x, y, top, yaw = BOARD_SITE[0], BOARD_SITE[1], BOARD_TOP, 0.0
            elif action.target == TABLE:
                x, y, top = table_spot(state, agent)
                yaw = 0.0
            else:
                o = state.objects[action.target]
                x, y, top, yaw = float(o.position[0]), float(o.position[1]), top_of(o, action.target), \
                    yaw_from_quat(o.quat)
            quats = top_grasp_quats(yaw, SYMMETRY[action.obj], cur)
            z = top + 2 * HALF[action.obj][2] + GRASP_LIFT + DROP
            return [Phase(Target((x, y, z + HOVER_PUT), quats)), Phase(Target((x, y, z), quats), release=action.obj),
                    Phase(home=True)]
        return []

    def rule_violations(self, state: SceneState, step: Step) -> list[str]:
        """Facts 4.5's task checks, then the hands' rules."""
        recipe = recipe_of(state.constraints)
        out = []
        puts = [a for a, act in step.actions.items() if act.verb == "PUT"]
        for agent, act in step.actions.items():
            if act.verb not in ("PICK", "PUT", WAIT):
                out.append(f"{agent}'s ACTION is not valid, only PICK, PUT and WAIT are allowed")
            elif act.verb == "PICK" and act.obj in FOODS and is_stacked(state, act.obj):
                out.append(f"{agent} can't PICK {act.obj}, it is already stacked")
            elif act.verb == "PUT":
                out += self._put_violations(state, agent, act, recipe)
        if len(puts) > 1:
            out.append("only one robot can PUT at a time")
        out += hand_rules(state, step, FOODS)
        return out

    def _put_violations(self, state: SceneState, agent: str, act: Action, recipe: tuple[str, ...]) -> list[str]:
        if act.obj not in FOODS:
            return [f"{agent}'s ACTION is invalid, {act.obj} does not exist in the environment"]
        out = []
        if state.held.get(agent) != act.obj:
            out.append(f"{agent} can't PUT {act.obj}, robot {agent} is not in contact with it")
        if act.target == TABLE:
            return out
        if act.target not in (BOARD, *FOODS):
            return out + [f"{agent}'s ACTION is invalid, target {act.target} not found"]
        if act.obj not in recipe:
            return out + [f"{act.obj} is not in the recipe, it can only be PUT on table"]
        i = recipe.index(act.obj)
        support = BOARD if i == 0 else recipe[i - 1]
        if act.target != support:
            out.append(f"recipe says {act.obj} must be put on {support}")
        elif support != BOARD:
            p = state.objects[support].position
            if math.hypot(p[0] - BOARD_SITE[0], p[1] - BOARD_SITE[1]) > BOARD_SUPPORT_RADIUS:
                out.append(f"{support} is not on {BOARD}")
        return out

    def success(self, state: SceneState) -> bool:
        """Facts 4.6: every recipe item rests on the one before it, the first on the board, none held."""
        return stacked_count(state) == len(recipe_of(state.constraints))

    def unmet(self, state: SceneState) -> list[str]:
        recipe, done = recipe_of(state.constraints), stacked_count(state)
        if done == len(recipe):
            return []
        return [f"the stack holds {done} of the recipe's {len(recipe)} items: {recipe[done]} is not on "
                f"{recipe[done - 1] if done else BOARD} (each item on the one before it, the first on {BOARD})"]

    # ------------------------------------------------------------------------------------------------ the expert

    def expert_step(self, state: SceneState) -> Step | None:
        """The next item goes on the stack by whoever holds it; every other robot with an empty hand picks the
        earliest item still to stack that lies on its side (so it is ready when its turn comes)."""
        recipe = recipe_of(state.constraints)
        done = stacked_count(state)
        if done == len(recipe):
            return None
        actions = {}
        putting = False
        nxt = recipe[done]
        holder = state.holder(nxt)
        if holder is not None:
            actions[holder] = Action("PUT", nxt, BOARD if done == 0 else recipe[done - 1])
            putting = True
        for a in self.agents:
            if a.name in actions:
                continue
            held = state.held.get(a.name)
            if held is None:
                todo = [f for f in recipe[done:] if side_of(state, f) == SIDE[a.name]]
                actions[a.name] = Action("PICK", todo[0]) if todo else Action(WAIT)
            elif held not in recipe[done:] and not putting:
                actions[a.name] = Action("PUT", held, TABLE)
                putting = True
            else:
                actions[a.name] = Action(WAIT)
        if all(act.verb == WAIT for act in actions.values()):
            return None
        return Step({a.name: actions[a.name] for a in self.agents})

    def s_base(self, task: TaskSpec) -> int:
        """The expert's rounds for the scene: items stacked one per round, each picked in an earlier round by the
        robot on its side, which holds one item at a time."""
        recipe = recipe_of(task.constraints)
        side = {f: "left" if task.objects[f].position[0] < 0 else "right" for f in recipe}
        held: dict[str, str | None] = {a.name: None for a in self.agents}
        done, rounds = 0, 0
        while done < len(recipe) and rounds < 4 * len(recipe):
            rounds += 1
            nxt = recipe[done]
            putter = next((a for a, h in held.items() if h == nxt), None)
            for a in held:
                if a == putter:
                    held[a] = None
                elif held[a] is None:
                    taken = set(held.values())
                    todo = [f for f in recipe[done + (putter is not None):]
                            if side[f] == SIDE[a] and f not in taken]
                    held[a] = todo[0] if todo else None
            done += putter is not None
        return rounds

    # --------------------------------------------------------------------------------------------- scene text

    def describe(self, state: SceneState) -> str:
        return scene_text.describe(state, tuple(a.name for a in self.agents), None)

    def describe_for(self, state: SceneState, agent: str) -> str:
        """Facts 4.7: an agent sees only the foods on its side, on the board or the stack, and in the hands."""
        return scene_text.describe(state, tuple(a.name for a in self.agents), agent)

    def parse_description(self, text: str) -> SceneState:
        """Foods back at their side's middle, on the board (or stack, each atop the one it names) or in a hand;
        a partial view's unseen foods lie on the other side. End effectors come back at the origin."""
        return scene_text.parse(text, self.name, tuple(a.name for a in self.agents))


def _on_panels(rng: np.random.Generator, panels: list[str]) -> dict[str, ObjectPose]:
    """The foods in order on `panels`, each jittered within its square."""
    objects = {}
    for food, panel in zip(FOODS, panels, strict=True):
        x, y = PANELS[panel]
        dx, dy = rng.uniform(-JITTER, JITTER, size=2)
        objects[food] = ObjectPose((x + float(dx), y + float(dy), TABLE_TOP_Z + HALF[food][2]), 0.0)
    return objects
