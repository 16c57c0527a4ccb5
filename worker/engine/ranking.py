"""The search for the best cached references (paper, section 3.2): every candidate tested, Pi for low-overlap
families, alpha for high-overlap ones in the order of its upper bound, so that the whole cache table is searched
without replaying candidates that cannot win. Each candidate meets ever tighter bounds, each dearer than the
one before, until one rules it out: back checking alone (the whole table in one pass), one collision check per
carried path (probe), a replay checking every COARSE-th point, then alpha itself. Each verdict is kept for the
task's search record."""

from __future__ import annotations

from dataclasses import dataclass, field

from sim.runner import Cell
from sim.task import TaskSpec
from worker.engine.similarity import Match, point_mapping, probe, reuse_ratio, same_context, upper_bounds
from worker.engine.task_model import CachedTask
from worker.engine.traces import TraceCache

COARSE = 4  # a candidate is first replayed with collisions checked at every COARSE-th point (a tighter bound)


@dataclass(frozen=True)
class Tested:
    """One candidate of a search and what similarity testing said of it."""

    task_id: str
    score: float | None  # alpha, the Pi score, or (skipped by the bound) alpha's upper bound
    similar: bool
    reason: str


@dataclass
class Ranking:
    """A search's outcome: the similar references, best first, and every candidate it looked at."""

    matches: list[Match] = field(default_factory=list)
    tested: list[Tested] = field(default_factory=list)
    skipped: int = 0  # candidates the bound ruled out without replaying them
    pool: list[CachedTask] = field(default_factory=list)  # the candidates, for a search of the next reference

    def merge(self, later: Ranking) -> None:
        """Take in a later search of the same pool: its verdicts replace the earlier ones of a candidate."""
        again = {t.task_id for t in later.tested}
        self.tested = [t for t in self.tested if t.task_id not in again] + later.tested
        self.skipped += later.skipped

    @property
    def best(self) -> Match | None:
        return self.matches[0] if self.matches else None


def _insert(matches: list[Match], match: Match, want: int) -> None:
    matches.append(match)
    matches.sort(key=lambda m: -m.similarity.score)
    del matches[want:]


def rank(cell: Cell, candidates: list[CachedTask], cur: TaskSpec, want: int = 1,
         traces: TraceCache | None = None, floor: float = 0.0) -> Ranking:  # noqa: C901
    """The `want` best similar references among `candidates` for the task the cell holds, each with a score
    above `floor`. Low overlap: Pi for every candidate (cheap). High overlap: alpha's upper bound for every
    candidate, then alpha in the order of the bounds, until no bound left can reach tau or beat the want-th
    best alpha found: the true best is never skipped, because alpha never exceeds its bound."""
    family = cell.family
    out = Ranking(pool=list(candidates))
    if family.overlap == "low":
        for task in candidates:
            sim = point_mapping(family, task.spec, cur)
            out.tested.append(Tested(task.id, round(sim.score, 4), sim.similar, sim.reason))
            if sim.similar and sim.score > floor:
                _insert(out.matches, Match(task, sim), want)
        return out
    traces = traces or TraceCache()
    tau = family.memo.tau or 1.0
    state = cell.twin.state()
    cell.checker.sync()
    fits = []
    for task in candidates:
        why = same_context(family, task.spec, cur)
        if why:
            out.tested.append(Tested(task.id, None, False, why))
        else:
            fits.append(task)
    ubs = upper_bounds(cell, fits, traces, state)
    bounded = sorted(zip(fits, ubs, strict=True), key=lambda b: (-b[1].score, b[0].id))
    for task, bound in bounded:
        ub = bound.score
        full = len(out.matches) == want
        beat = max(floor, out.matches[-1].similarity.score) if full else floor
        if ub < tau or (ub <= beat and (full or floor > 0.0)):
            out.skipped += 1
            out.tested.append(Tested(task.id, round(ub, 4), False,
                                     f"alpha at most {ub:.3f}, below tau {tau}" if ub < tau
                                     else f"alpha at most {ub:.3f}, cannot beat {beat:.3f}"))
            continue
        need = max(tau, beat)
        first = probe(cell, task, traces, state, bound, need)
        if first.score < need:  # a path that starts in a collision rules it out at once
            out.skipped += 1
            out.tested.append(Tested(task.id, round(first.score, 4), False, first.reason))
            continue
        coarse = reuse_ratio(cell, task, cur, traces, floor=need, bounds=first.alphas, state=state, stride=COARSE)
        if coarse.score < need:  # the cheap replay already rules it out
            out.skipped += 1
            out.tested.append(Tested(task.id, round(coarse.score, 4), False, coarse.reason))
            continue
        sim = reuse_ratio(cell, task, cur, traces, floor=need, bounds=coarse.alphas, state=state)
        out.tested.append(Tested(task.id, round(sim.score, 4), sim.similar, sim.reason))
        if sim.similar and sim.score > floor:
            _insert(out.matches, Match(task, sim), want)
    return out


def search(cell: Cell, candidates: list[CachedTask], cur: TaskSpec, traces: TraceCache | None = None) -> Match | None:
    """The best similar reference among `candidates` for the task the cell holds, or None."""
    return rank(cell, candidates, cur, 1, traces).best
