"""MeCoBench scenarios (paper, appendix A): `random` (the family's sampler), `similar` (a perturbed copy of
a cached task that the family's similarity test accepts), `dissimilar` (a sampled task no cached task is
similar to). Reproducible from the seed and the cache contents."""

from __future__ import annotations

import json
import math

import numpy as np

from sim.runner import Cell
from sim.task import ObjectPose, TaskSpec
from worker.engine.ranking import search
from worker.engine.similarity import point_mapping, reuse_ratio
from worker.engine.store import CacheStore, InMemoryStore
from worker.engine.task_model import CachedTask, signature

MODES = ("random", "similar", "dissimilar")
ALIASES = {"S1": "random", "S2": "similar", "S3": "dissimilar"}
SHIFT = 0.02  # [m] largest position change of a similar task's object
TURN = 0.15  # [rad] largest yaw change
SETTLE_TOL = 0.01  # [m] a generated scene must rest where it was put


def _perturb(spec: TaskSpec, rng: np.random.Generator, scale: float) -> TaskSpec:
    objects = {}
    for name, pose in sorted(spec.objects.items()):
        dx, dy = rng.uniform(-SHIFT, SHIFT, size=2) * scale
        x, y, z = pose.position
        objects[name] = ObjectPose((x + dx, y + dy, z), (pose.yaw + rng.uniform(-TURN, TURN) * scale) % (2 * math.pi))
    # The scene seed stays: what a family's reset physics draws from it (a push that curves a cable) stays too.
    return TaskSpec(spec.family, objects, dict(spec.obstacles), spec.constraints, spec.seed)


def _rests(cell: Cell, spec: TaskSpec) -> bool:
    """The scene is not refused and settling moved no object further than SETTLE_TOL from where it was put, or
    from where the family's reset physics put it."""
    settling = cell.reset(spec)
    return settling.refusal is None and all(d < SETTLE_TOL for d in settling.moved.values())


def _content(task: CachedTask) -> tuple[str, str]:
    """An order of cached tasks by what they are: creation order (or an id) would depend on which of two
    concurrent jobs committed first."""
    return task.signature, json.dumps(task.spec.to_dict(), sort_keys=True)


def scenario(cell: Cell, store: CacheStore, mode: str, seed: int, attempts: int = 30) -> TaskSpec:
    """One task of the scenario. `similar` falls back to a random task when the cache is empty."""
    mode = ALIASES.get(mode, mode)
    family = cell.family
    rng = np.random.default_rng(seed)
    if mode == "random":
        return family.sample(seed)
    cached = sorted(store.cache_table(family.name), key=_content)
    if mode == "similar":
        if not cached:
            return family.sample(seed)
        ref = cached[int(rng.integers(len(cached)))]
        for k in range(attempts):
            spec = _perturb(ref.spec, rng, scale=1.0 - k / attempts)
            if not _rests(cell, spec):
                continue
            sim = point_mapping(family, ref.spec, spec) if family.overlap == "low" else reuse_ratio(cell, ref, spec)
            if sim.similar:
                return spec
        return ref.spec
    if mode == "dissimilar":
        spec = family.sample(seed)
        for k in range(attempts):
            spec = family.sample(int(rng.integers(1_000_000, 2_000_000)) if k else seed)
            cell.reset(spec)
            if search(cell, cached, spec) is None:
                return spec
        return spec
    raise ValueError(f"unknown scenario {mode!r}; valid: {', '.join(MODES)} (or S1, S2, S3)")


def similar_to_expert(cell: Cell, seed: int) -> tuple[CachedTask, TaskSpec] | None:
    """The expert's solution of the family's scene `seed` as the one cached task, and a similar task made
    against it (for benchmarks and tests of reuse); None if the expert fails."""
    family = cell.family
    spec = family.sample(seed)
    expert = cell.run_expert(spec, seed)
    if not expert.success:
        return None
    ref = CachedTask(family.name, spec, expert.plan, len(expert.plan.steps), signature(family, spec))
    store = InMemoryStore()
    store.add(ref)
    store.refresh(family.name, family.memo.k)
    return ref, scenario(cell, store, "similar", seed)
