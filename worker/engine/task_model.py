"""The task model of the cache: a solved task T = (C, E) with its canonical form, plan, step count S and
frequency f(T)."""

from __future__ import annotations

import hashlib
import itertools
import json
import time
import uuid
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from sim.plan import Plan
from sim.task import TaskSpec

if TYPE_CHECKING:  # the store reads tasks in the service process, which loads no family (and no MuJoCo)
    from sim.families.family import Family

HIGH_GRID = 0.05  # [m] position grid of a high-overlap task's canonical form
YAW_GRID = 0.5  # [rad]
_clock = itertools.count()


def canonical(family: Family, spec: TaskSpec) -> dict[str, Any]:
    """The canonical form of T = (C, E): C is the family and its constraints; E is, for low-overlap families,
    the region of every object (what the point mapping Pi compares), for high-overlap ones the object poses on a
    5 cm / 0.5 rad grid. Two tasks with one canonical form are redundant in the cache."""
    out: dict[str, Any] = {"family": family.name, "constraints": list(spec.constraints)}
    if family.overlap == "low":
        out["regions"] = {o: family.region_of(o, p.position) for o, p in sorted(spec.objects.items())}
    else:
        out["objects"] = {o: [round(v / HIGH_GRID) for v in p.position[:2]] + [round(p.yaw / YAW_GRID)]
                          for o, p in sorted(spec.objects.items())}
    if spec.obstacles:
        out["obstacles"] = {o: [round(v / HIGH_GRID) for v in p.position] for o, p in sorted(spec.obstacles.items())}
    if spec.params:
        out["params"] = spec.params
    return out


def _digest(form: dict[str, Any], n: int) -> str:
    return hashlib.sha1(json.dumps(form, sort_keys=True, separators=(",", ":")).encode()).hexdigest()[:n]


def signature(family: Family, spec: TaskSpec) -> str:
    return _digest(canonical(family, spec), 16)


def exact_key(spec: TaskSpec) -> str:
    """The scene exactly (floats as their shortest repr, which round-trips), of a stated spec (Family.stated):
    equal keys, identical tasks. Scene parameters count where a family has them (other keys stay as they were)."""
    def poses(d: dict) -> dict:  # noqa: ANN001
        return {n: [*p.position, p.yaw] for n, p in d.items()}
    form = {"family": spec.family, "objects": poses(spec.objects), "obstacles": poses(spec.obstacles),
            "constraints": list(spec.constraints)}
    if spec.params:
        form["params"] = spec.params
    if spec.start:  # a plan is served as it is only from where it started
        form["start"] = {r: list(q) for r, q in spec.start.items()}
    if spec.scaling != (1.0, 1.0):  # nor at another speed
        form["scaling"] = list(spec.scaling)
    return _digest(form, 40)


def context_key(family: Family, spec: TaskSpec) -> str:
    """What a cached task must share with the current one to be a candidate at all: the constraints C, the
    objects and obstacles (an obstacle's region, where the family has regions for it) and, for low overlap,
    every object's region, which is exactly when the point mapping Pi can hold. Candidates are looked up by
    this key, never scanned."""
    form: dict[str, Any] = {"family": family.name, "constraints": list(spec.constraints),
                            "objects": sorted(spec.objects),
                            "obstacles": {o: family.obstacle_region(o, p) for o, p in sorted(spec.obstacles.items())}}
    if family.overlap == "low":
        form["regions"] = {o: family.region_of(o, p.position) for o, p in sorted(spec.objects.items())}
    return _digest(form, 40)


@dataclass
class CachedTask:
    """One solved task in the global table; the cache table is the top k of these by frequency."""

    family: str
    spec: TaskSpec
    plan: Plan
    steps: int  # S, the effective step count: executed steps of the plan
    signature: str
    frequency: int = 0  # f(T): how often it served as the reference of another task
    id: str = field(default_factory=lambda: uuid.uuid4().hex)
    created: int = field(default_factory=lambda: next(_clock))
    last_used: int = -1
    created_at: float = field(default_factory=time.time)
    exact_key: str = ""  # see exact_key(); empty for an entry written before the keys existed
    context_key: str = ""  # see context_key()
    pinned: bool = False  # an operator's trusted entry: in the cache table whatever its frequency
    fingerprint: str = ""  # of the twin that validated it (sim/fingerprint.py); "": not stated (engine.fresh)

    @classmethod
    def solved(cls, family: Family, spec: TaskSpec, plan: Plan, fingerprint: str = "") -> CachedTask:
        """A solved task as the engine offers it to the cache, with its keys and its twin's fingerprint."""
        return cls(family.name, spec, plan, len(plan.steps), signature(family, spec),
                   exact_key=exact_key(spec), context_key=context_key(family, spec), fingerprint=fingerprint)

    def touch(self) -> None:
        self.last_used = next(_clock)

    @property
    def recency(self) -> int:
        return max(self.created, self.last_used)

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "family": self.family, "spec": self.spec.to_dict(), "plan": self.plan.to_dict(),
                "steps": self.steps, "signature": self.signature, "frequency": self.frequency,
                "created": self.created, "last_used": self.last_used, "created_at": self.created_at,
                "exact_key": self.exact_key, "context_key": self.context_key, "pinned": self.pinned,
                "fingerprint": self.fingerprint}

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> CachedTask:
        return cls(raw["family"], TaskSpec.from_dict(raw["spec"]), Plan.from_dict(raw["plan"]), raw["steps"],
                   raw["signature"], raw["frequency"], raw["id"], raw["created"], raw["last_used"], raw["created_at"],
                   raw.get("exact_key", ""), raw.get("context_key", ""), raw.get("pinned", False),
                   raw.get("fingerprint", ""))
