"""The foods, panels, cutting board and recipes of Make Sandwich (facts 4.2 to 4.5), and what a scene state says
of them: what a food rests on, which side it lies on, how much of the recipe is stacked."""

from __future__ import annotations

import itertools
import math

from sim.plan import Point
from sim.scene import TABLE_TOP_Z
from sim.state import ObjectState, SceneState

FOODS = ("bread_slice1", "bread_slice2", "bacon", "cheese", "tomato", "cucumber", "ham", "beef_patty")
HALF = {"bread_slice1": (0.07, 0.07, 0.015), "bread_slice2": (0.07, 0.07, 0.015), "bacon": (0.06, 0.035, 0.005),
        "cheese": (0.07, 0.07, 0.005), "tomato": (0.06, 0.06, 0.005), "cucumber": (0.06, 0.06, 0.005),
        "ham": (0.06, 0.06, 0.005), "beef_patty": (0.06, 0.06, 0.005)}  # collider half-extents [m] (facts 4.3)
MASS = {"bread_slice1": 0.294, "bread_slice2": 0.294, "bacon": 0.084, "cheese": 0.196}  # others 0.144 [kg]
SYMMETRY = {food: 2 if food == "bacon" else 4 for food in FOODS}
PANELS = {"panel1": (-0.8, 0.6), "panel2": (-0.8, 0.4), "panel3": (-0.6, 0.6), "panel4": (-0.6, 0.4),
          "panel5": (-0.4, 0.6), "panel6": (-0.4, 0.4), "panel7": (0.4, 0.6), "panel8": (0.4, 0.4),
          "panel9": (0.6, 0.6), "panel10": (0.6, 0.4), "panel11": (0.8, 0.6), "panel12": (0.8, 0.4),
          "panel13": (1.0, 0.6), "panel14": (1.0, 0.4)}
LEFT, RIGHT = tuple(PANELS)[:6], tuple(PANELS)[6:]
JITTER = 0.025  # [m] a food's position within its panel, in x and y (facts 4.4)
BOARD = "cutting_board"
BOARD_CENTRE = (0.0, 0.5, 0.16)
BOARD_HALF = (0.17, 0.25, 0.02)
BOARD_TOP = BOARD_CENTRE[2] + BOARD_HALF[2]
BOARD_SITE = (0.0, 0.55)  # where the first item is put (facts 4.2: the board's site)
BOARD_SUPPORT_RADIUS = 0.4  # [m] a support food must lie this near the board (facts 4.5)
TABLE = "table"
TABLE_FREE = 0.10  # [m] a "table" panel's centre is further than this from every food
RECIPES = {"bacon": ("bread_slice1", "bacon", "cheese", "tomato", "bread_slice2"),
           "vegetarian": ("bread_slice1", "cheese", "tomato", "cucumber", "bread_slice2"),
           "beef_patty": ("bread_slice1", "beef_patty", "cheese", "tomato", "bread_slice2"),
           "ham": ("bread_slice1", "ham", "cheese", "tomato", "cucumber", "bread_slice2")}
SIDE = {"Dave": "left", "Chad": "right"}  # facts 4.1: Dave reaches x < 0, Chad x > 0
HOVER_PICK, HOVER_PUT = 0.10, 0.15  # [m] above the grasp / put point (facts 4.5)
GRASP_LIFT = 0.001  # [m] the palm or disk above a food's top face when it grasps
DROP = 0.004  # [m] a put food's bottom above its support's top when let go
COLOUR = {"bread_slice1": (0.87, 0.68, 0.38, 1), "bread_slice2": (0.87, 0.68, 0.38, 1),
          "bacon": (0.78, 0.30, 0.25, 1), "cheese": (0.98, 0.82, 0.20, 1), "tomato": (0.85, 0.12, 0.10, 1),
          "cucumber": (0.35, 0.65, 0.25, 1), "ham": (0.95, 0.62, 0.65, 1), "beef_patty": (0.40, 0.22, 0.12, 1)}
# Visual discs of the round foods (facts 4.3): (radius, half-height, offsets of the discs) [m].
DISCS = {"beef_patty": (0.06, 0.006, ((0, 0, 0),)), "tomato": (0.06, 0.004, ((0, 0, 0),)),
         "cucumber": (0.03, 0.002, ((-0.02, -0.01, 0), (0.0, -0.01, 0.002), (0.02, 0.01, 0))),
         "ham": (0.05, 0.002, ((-0.01, 0, 0), (0.01, 0, 0.002)))}


def recipe_text(name: str, items: tuple[str, ...]) -> str:
    """The recipe as a task constraint names it: "<name>_sandwich: item, item, ..."."""
    return f"{name}_sandwich: {', '.join(items)}"


def recipe_options() -> tuple[str, ...]:
    """Every recipe constraint a task may name: the four recipes with their middles in any order."""
    out = []
    for name, items in RECIPES.items():
        for middle in itertools.permutations(items[1:-1]):
            out.append(recipe_text(name, (items[0], *middle, items[-1])))
    return tuple(out)


def recipe_of(constraints: tuple[str, ...]) -> tuple[str, ...]:
    """The recipe's items, bottom first, from a task's constraints (the first recipe if it names none)."""
    for c in constraints:
        name, _, items = c.partition(":")
        if name.endswith("_sandwich") and items:
            return tuple(i.strip() for i in items.split(","))
    return RECIPES["bacon"]


def top_of(o: ObjectState, food: str) -> float:
    """The height of a food's top face: where it is grasped and what is put on it rests."""
    return float(o.position[2]) + HALF[food][2]


def region_of(position: Point) -> str:
    """Pi's three regions (paper, appendix): the board's left, the board (the first item's place,
    "cutting_board", or above it, "stack"), its right."""
    x, y, z = position[0], position[1], position[2]
    if abs(x - BOARD_CENTRE[0]) <= BOARD_HALF[0] and abs(y - BOARD_CENTRE[1]) <= BOARD_HALF[1]:
        return BOARD if z < BOARD_TOP + 0.02 else "stack"
    return "left" if x < BOARD_CENTRE[0] else "right"


def support_of(state: SceneState, food: str) -> str | None:
    """What a resting food lies on: the board, the food it touches below it, or None (the table, or held)."""
    o = state.objects[food]
    if state.holder(food) is not None:
        return None
    if BOARD in o.touching:
        return BOARD
    under = [f for f in o.touching if f in state.objects and f != food
             and state.objects[f].position[2] < o.position[2] - 0.002]
    return max(under, key=lambda f: state.objects[f].position[2]) if under else None


def stacked_count(state: SceneState) -> int:
    """How many items of the recipe already stand in order on the board (facts 4.6's contact chain)."""
    recipe = recipe_of(state.constraints)
    n = 0
    for i, food in enumerate(recipe):
        if support_of(state, food) != (BOARD if i == 0 else recipe[i - 1]):
            break
        n += 1
    return n


def side_of(state: SceneState, food: str) -> str | None:
    """"left" or "right" for a food lying on the table, None on the board, a food or a hand."""
    if state.holder(food) is not None or support_of(state, food) is not None:
        return None
    return "left" if state.objects[food].position[0] < 0 else "right"


def is_stacked(state: SceneState, food: str) -> bool:
    """The food rests on the board or on another food: it can't be picked (facts 4.5)."""
    return support_of(state, food) is not None


def table_spot(state: SceneState, agent: str) -> Point:
    """Facts 4.5: the first panel on the agent's side whose centre is further than TABLE_FREE from every food."""
    panels = LEFT if SIDE[agent] == "left" else RIGHT
    for p in panels:
        x, y = PANELS[p]
        if all(math.hypot(o.position[0] - x, o.position[1] - y) > TABLE_FREE for o in state.objects.values()):
            return (x, y, TABLE_TOP_Z)
    x, y = PANELS[panels[0]]
    return (x, y, TABLE_TOP_Z)
