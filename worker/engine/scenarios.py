"""MeCoBench scenarios (paper, section 4 and appendix A), drawn from the family's own sampler: `random` (S1, the
sampler as it is), `similar` (S2, a sampled task kept only if similarity testing against the live cache says
similar: alpha >= tau, or Pi holds), `dissimilar` (S3, kept only if nothing is similar). `near` is an easier
variant under its own name, not the paper's: a cached task with its objects moved a little (at most SHIFT and
TURN), which the family's similarity test accepts. Each scenario says what its best reference scored.
Reproducible from the seed and the cache contents."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace

import numpy as np

from sim.errors import MecoError
from sim.names import SCENARIO_ALIASES, SCENARIO_MODES
from sim.runner import Cell
from sim.task import SAMPLERS, ObjectPose, TaskSpec
from worker.engine.ranking import Ranking, rank
from worker.engine.similarity import point_mapping, reuse_ratio
from worker.engine.store import CacheStore, InMemoryStore
from worker.engine.task_model import CachedTask
from worker.engine.traces import TraceCache

MODES, ALIASES = SCENARIO_MODES, SCENARIO_ALIASES
SHIFT = 0.02  # [m] largest position change of a near task's object
TURN = 0.15  # [rad] largest yaw change
SETTLE_TOL = 0.01  # [m] a generated scene must rest where it was put
DRAWS = 400  # sampled scenes a similar or dissimilar scenario tries before it gives up


class NoScenario(MecoError, LookupError):
    """The sampler gave no task of the scenario within its draws (a cache too small to be similar to)."""


@dataclass(frozen=True)
class Scenario:
    """A scenario task and what similarity testing said of it against the cache table when it was made."""

    spec: TaskSpec
    reference: str | None = None  # the best similar cached task (S2, near), or the nearest one tested (S3)
    score: float | None = None  # its alpha (high overlap) or Pi score (low overlap)
    verdict: str = ""  # e.g. "alpha 0.912 reusable (0.85)", "every object stays in its region"
    draws: int = 1  # sampled scenes tried

    def to_dict(self) -> dict:
        return {"reference": self.reference, "score": self.score, "verdict": self.verdict, "draws": self.draws}


def _perturb(spec: TaskSpec, rng: np.random.Generator, scale: float) -> TaskSpec:
    objects = {}
    for name, pose in sorted(spec.objects.items()):
        dx, dy = rng.uniform(-SHIFT, SHIFT, size=2) * scale
        x, y, z = pose.position
        objects[name] = ObjectPose((x + dx, y + dy, z), (pose.yaw + rng.uniform(-TURN, TURN) * scale) % (2 * math.pi))
    # The scene parameters stay (a push that curves a cable): only the objects move.
    return replace(spec, objects=objects)


def _rests(cell: Cell, spec: TaskSpec) -> bool:
    """The scene is not refused and settling moved no object further than SETTLE_TOL from where it was put, or
    from where the family's reset physics put it."""
    settling = cell.reset(spec)
    return settling.refusal is None and all(d < SETTLE_TOL for d in settling.moved.values())


def _content(task: CachedTask) -> tuple[str, str]:
    """An order of cached tasks by what they are: creation order (or an id) would depend on which of two
    concurrent jobs committed first."""
    return task.signature, json.dumps(task.spec.to_dict(), sort_keys=True)


def _best(ranking: Ranking, spec: TaskSpec, draws: int) -> tuple[bool, Scenario]:
    """Whether `spec` is similar to a cached task, and its scenario: its best similar reference, or else the
    best-scored candidate it was tested with."""
    if ranking.best is not None:
        m = ranking.best
        return True, Scenario(spec, m.task.id, round(m.similarity.score, 4), m.similarity.reason, draws)
    top = max(((t, t.score) for t in ranking.tested if t.score is not None), key=lambda ts: ts[1], default=None)
    if top is None:
        return False, Scenario(spec, None, None, "nothing similar (no candidate shares its context)", draws)
    nearest, score = top
    return False, Scenario(spec, nearest.task_id, score, f"nothing similar; nearest: {nearest.reason}", draws)


def scenario(cell: Cell, store: CacheStore, mode: str, seed: int, attempts: int = 30, draws: int = DRAWS,
             traces: TraceCache | None = None, sampler: str = SAMPLERS[0]) -> Scenario:
    """One task of the scenario, drawn from the family's `sampler` (MeCoBench's by default). `similar` and
    `near` fall back to a random task when the cache is empty; `similar` and `dissimilar` raise NoScenario when
    no draw qualifies."""
    mode = ALIASES.get(mode, mode)
    family = cell.family
    rng = np.random.default_rng(seed)
    if mode == "random":
        return Scenario(family.draw(seed, sampler), verdict=f"the {sampler} sampler as it is")
    cached = sorted(store.cache_table(family.name), key=_content)
    if mode == "near":
        return _near(cell, cached, rng, seed, attempts)
    if mode not in ("similar", "dissimilar"):
        raise ValueError(f"unknown scenario {mode!r}; valid: {', '.join(MODES)} (or S1, S2, S3)")
    if mode == "similar" and not cached:
        return Scenario(family.draw(seed, sampler), verdict="empty cache: a random task")
    traces = traces or TraceCache()
    for k in range(draws):
        # Never the seed's own scene: that is S1's task of the seed, and a deployed run that admitted it in S1
        # would meet it again in S2 or S3 as an identical task (15 of 40 MeCo S2 tasks of the reduced run did).
        spec = family.draw(int(rng.integers(1_000_000, 2_000_000)), sampler)
        if mode == "similar" and family.overlap == "low" and not any(
                point_mapping(family, c.spec, spec).similar for c in cached):
            continue  # Pi needs no physics: most draws are ruled out before a reset
        if not _rests(cell, spec):
            continue
        similar, out = _best(rank(cell, cached, spec, 1, traces), spec, k + 1)
        if similar == (mode == "similar"):
            return out
    raise NoScenario(f"no {mode} {family.name} task in {draws} sampled scenes against a cache table of "
                     f"{len(cached)}")


def _near(cell: Cell, cached: list[CachedTask], rng: np.random.Generator, seed: int, attempts: int) -> Scenario:
    family = cell.family
    if not cached:
        return Scenario(family.sample(seed), verdict="empty cache: a random task")
    ref = cached[int(rng.integers(len(cached)))]
    for k in range(attempts):
        spec = _perturb(ref.spec, rng, scale=1.0 - k / attempts)
        if not _rests(cell, spec):
            continue
        sim = point_mapping(family, ref.spec, spec) if family.overlap == "low" else reuse_ratio(cell, ref, spec)
        if sim.similar:
            return Scenario(spec, ref.id, round(sim.score, 4), sim.reason, k + 1)
    return Scenario(ref.spec, ref.id, 1.0, "the cached task itself (no perturbation rested and stayed similar)",
                    attempts)


def similar_to_expert(cell: Cell, seed: int) -> tuple[CachedTask, TaskSpec] | None:
    """The expert's solution of the family's scene `seed` as the one cached task, and a similar task made
    against it (for benchmarks and tests of reuse); None if the expert fails."""
    family = cell.family
    spec = family.sample(seed)
    expert = cell.run_expert(spec, seed)
    if not expert.success:
        return None
    ref = CachedTask.solved(family, spec, expert.plan)
    store = InMemoryStore()
    store.add(ref)
    store.refresh(family.name, family.memo.k)
    return ref, scenario(cell, store, "near", seed).spec
