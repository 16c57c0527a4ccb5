"""Sort Cubes' expert: the fewest rounds, then fewest moves, that put every cube on its own plate, searched over
panel layouts; s_base is that plan's length for a task's scene."""

from __future__ import annotations

import heapq
import itertools
import math

from sim.families.sort_cubes.layout import GOAL, REACH, TARGET_PANELS, panel_of, region_of
from sim.plan import WAIT, Action, Step
from sim.state import SceneState
from sim.task import TaskSpec


def s_base(task: TaskSpec, cubes: tuple[str, ...]) -> int:
    """The expert's rounds from the task's scene, each cube in the region its pose falls in (no physics)."""
    where = tuple(region_of(task.objects[c].position) for c in cubes)
    return len(_solve(where, cubes))


def expert_step(state: SceneState, agents: tuple[str, ...], cubes: tuple[str, ...]) -> Step | None:
    """The first round of the expert's plan from where the cubes are now; None once they are sorted."""
    where = tuple(panel_of(state, c) for c in cubes)
    moves = _solve(where, cubes)
    if not moves:
        return None
    return Step({a: moves[0].get(a, Action(WAIT)) for a in agents})


def _moves_of(where: tuple[str, ...], cubes: tuple[str, ...]) -> list[tuple[dict[str, Action], tuple[str, ...]]]:
    """Every set of simultaneous moves, with the layout it leaves: each robot moves at most one cube between two
    panels it reaches; no panel is touched by two robots; destinations are free and allowed for the cube."""
    occupied = set(where)
    per_robot: dict[str, list[tuple[int, str, str] | None]] = {}  # None: the robot moves no cube
    for agent, reach in REACH.items():
        options: list[tuple[int, str, str] | None] = [None]
        for i, p in enumerate(where):
            if p not in reach:
                continue
            for q in reach:
                if q == p or q in occupied:
                    continue
                if q in TARGET_PANELS and q != GOAL[cubes[i]]:
                    continue
                options.append((i, p, q))
        per_robot[agent] = options
    out = []
    for combo in itertools.product(*per_robot.values()):
        used: set[str] = set()
        moved: set[int] = set()
        ok = True
        acts = {}
        nxt = list(where)
        for agent, option in zip(per_robot, combo, strict=True):
            if option is None:
                continue
            i, p, q = option
            if p in used or q in used or i in moved:
                ok = False
                break
            used |= {p, q}
            moved.add(i)
            acts[agent] = Action("PICK", cubes[i], q)
            nxt[i] = q
        if ok and acts:
            out.append((acts, tuple(nxt)))
    return out


def _solve(where: tuple[str, ...], cubes: tuple[str, ...]) -> list[dict[str, Action]]:
    """Fewest rounds, then fewest moves, to put every cube on its own plate (Dijkstra over panel layouts)."""
    goal = tuple(GOAL[c] for c in cubes)
    frontier: list[tuple[int, int, int, tuple[str, ...]]] = [(0, 0, 0, where)]
    parent: dict[tuple[str, ...], tuple[tuple[str, ...], dict[str, Action]] | None] = {where: None}
    best: dict[tuple[str, ...], tuple[int, int]] = {where: (0, 0)}
    tie = itertools.count(1)
    while frontier:
        rounds, nmoves, _, layout = heapq.heappop(frontier)
        if best.get(layout, (rounds, nmoves)) < (rounds, nmoves):
            continue
        if layout == goal:
            path = []
            link = parent[layout]
            while link is not None:
                layout, acts = link
                path.append(acts)
                link = parent[layout]
            return path[::-1]
        for acts, nxt_t in _moves_of(layout, cubes):
            cost = (rounds + 1, nmoves + len(acts))
            if cost < best.get(nxt_t, (math.inf, math.inf)):
                best[nxt_t] = cost
                parent[nxt_t] = (layout, acts)
                heapq.heappush(frontier, (*cost, next(tie), nxt_t))
    return []
