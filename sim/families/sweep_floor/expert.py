"""Sweep Floor's expert: cube by cube, both tools to it, Bob sweeps it; then Alice dumps. And S_base, its count."""

from __future__ import annotations

from sim.families.sweep_floor.layout import CUBES, at_cube, in_bin, where
from sim.families.sweep_floor.rules import success
from sim.plan import WAIT, Action, Step
from sim.state import SceneState
from sim.task import TaskSpec


def expert_step(state: SceneState) -> Step | None:
    """Cubes nearest to Alice first (the dustpan then never comes down on a cube): both MOVE to it, then Bob
    SWEEPs it while Alice WAITs; once none is left on the table, Alice DUMPs while Bob WAITs."""
    if success(state):
        return None
    places = {c: where(state, c) for c in CUBES}
    if "lost" in places.values():
        return None
    # By y as the scene text gives it, so the stand-in reading the text picks the same cube.
    table = sorted((c for c in CUBES if places[c] == "table"),
                   key=lambda c: (float(f"{state.objects[c].position[1]:.2f}"), CUBES.index(c)))
    if not table:
        return Step({"Alice": Action("DUMP"), "Bob": Action(WAIT)})
    cube = table[0]
    if at_cube(state, "Alice", cube) and at_cube(state, "Bob", cube):
        return Step({"Alice": Action(WAIT), "Bob": Action("SWEEP", cube)})
    return Step({"Alice": Action("MOVE", cube), "Bob": Action("MOVE", cube)})


def s_base(task: TaskSpec) -> int:
    """MOVE and SWEEP per cube on the table, then one DUMP."""
    n = sum(not in_bin(p.position) for p in task.objects.values())
    return 2 * n + 1 if n else 0
