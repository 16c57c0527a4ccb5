"""What a task's search tested and why it chose as it did, kept with the task (`GET /v1/tasks/{id}`,
`search`) so that a miss can be explained: the candidates with their scores and reasons, the reference used,
and the S-Planner attempts that sent the engine on to the next reference."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from sim.families.family import Family
from sim.task import TaskSpec
from worker.engine.ranking import Ranking, Tested
from worker.engine.similarity import Match, displacement

RECORDED = 10  # candidates kept in a record, best first
EXPLAINED = 3  # on a miss of a low-overlap family, this many nearest cache-table tasks are explained
NEAR_ALPHA = 0.1  # a miss is near when the best alpha came within this of tau
KNOWN_REGIONS = 4096  # cached tasks whose regions a worker keeps


@dataclass(frozen=True)
class Attempt:
    """One reference the S-Planner tried and how it went."""

    task_id: str
    outcome: str


def regions(family: Family, spec: TaskSpec) -> dict[str, str | None]:
    return {o: family.region_of(o, p.position) for o, p in sorted(spec.objects.items())}


def regions_apart(ref: dict[str, str | None], cur: dict[str, str | None]) -> list[str]:
    """The objects that lie in another region in `cur` than in `ref` (what keeps Pi from holding)."""
    return [o for o, r in cur.items() if o in ref and ref[o] != r]


def why_missed(family: Family, specs: dict[str, TaskSpec], spec: TaskSpec, ranking: Ranking,
               known: dict[str, dict[str, str | None]]) -> list[Tested]:
    """A low-overlap miss finds no candidate by its key, so nothing was tested: explain the cache-table tasks
    (`specs`, their scenes by id) nearest to it instead, fewest objects in another region first. `known` keeps
    the cached tasks' regions between searches (a cached scene never changes)."""
    if family.overlap != "low" or ranking.tested:
        return []
    if len(known) > KNOWN_REGIONS:
        known.clear()
    mine = regions(family, spec)
    out, apart = [], {}
    constraints = tuple(spec.constraints)
    for task_id, ref in specs.items():
        if tuple(ref.constraints) != constraints:
            out.append((1_000, 0.0, task_id, "different task constraints"))
        elif ref.objects.keys() != spec.objects.keys() or ref.obstacles.keys() != spec.obstacles.keys():
            out.append((1_000, 0.0, task_id, "different objects or obstacles"))
        else:
            if task_id not in known:
                known[task_id] = regions(family, ref)
            apart[task_id] = regions_apart(known[task_id], mine)
    # Fewest objects apart first, then the least displacement, measured only where it can decide the order.
    counts = sorted(len(a) for a in apart.values())
    cut = counts[min(EXPLAINED, len(counts)) - 1] if counts else 0
    for task_id, objs in apart.items():
        if len(objs) > cut:
            continue
        what = (f"region of {objs[0]} differs" if len(objs) == 1
                else f"regions of {', '.join(objs)} differ") if objs else "an obstacle differs"
        out.append((len(objs), displacement(specs[task_id], spec), task_id, what))
    out.sort()
    return [Tested(i, None, False, why) for _, _, i, why in out[:EXPLAINED]]


def _near(family: Family, ranking: Ranking) -> bool:
    if family.overlap == "low":
        return any(t.reason.startswith("region of ") for t in ranking.tested)
    tau = family.memo.tau or 1.0
    return any(t.score is not None and not t.reason.startswith("alpha at most") and tau - NEAR_ALPHA <= t.score < tau
               for t in ranking.tested)


def record(family: Family, ranking: Ranking, attempts: list[Attempt], used: Match | None) -> dict[str, Any]:
    """The task's search as stored with it; `summary` is one line for a dashboard."""
    tested = sorted(ranking.tested, key=lambda t: (not t.similar, -(t.score or 0.0)))
    if used is not None:
        summary = f"reference {used.task.id} ({used.similarity.reason})"
        failed = [a for a in attempts if a.task_id != used.task.id]
        if failed:
            summary += f" after {len(failed)} other reference(s) failed in the S-Planner"
    elif tested:
        summary = f"miss: nearest {tested[0].task_id}: {tested[0].reason}"
    else:
        summary = "miss: no cached task of this family"
    return {"summary": summary, "near_miss": used is None and _near(family, ranking),
            "tested": len(ranking.tested), "skipped": ranking.skipped,
            "candidates": [{"id": t.task_id, "score": t.score, "similar": t.similar, "reason": t.reason}
                           for t in tested[:RECORDED]],
            "used": used.task.id if used else None,
            "attempts": [{"id": a.task_id, "outcome": a.outcome} for a in attempts]}
