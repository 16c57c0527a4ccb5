"""A task as the twin sees it: which family, and where its objects are (the E of T = (C, E))."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

# The scene samplers every family offers (Family.draw): MeCoBench's (the paper's appendix; the default
# everywhere) and RoCoBench's own layout, where the two differ (where they do not, the same scenes).
SAMPLERS = ("mecobench", "rocobench")

@dataclass(frozen=True)
class ObjectPose:
    """An object's resting pose: position of its body origin in the world [m] and yaw about z [rad]."""

    position: tuple[float, float, float]
    yaw: float = 0.0

    def __post_init__(self) -> None:
        # Micrometre and microradian precision: the canonical form round-trips through JSON exactly.
        object.__setattr__(self, "position", tuple(round(float(v), 6) for v in self.position))
        object.__setattr__(self, "yaw", round(float(self.yaw) % (2 * math.pi), 6))

    def to_dict(self) -> dict[str, Any]:
        return {"position": list(self.position), "yaw": self.yaw}

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> ObjectPose:
        x, y, z = (float(v) for v in raw["position"])
        return cls((x, y, z), float(raw.get("yaw", 0.0)))


@dataclass(frozen=True)
class TaskSpec:
    """Everything that varies between two tasks of one family."""

    family: str
    objects: dict[str, ObjectPose]
    obstacles: dict[str, ObjectPose] = field(default_factory=dict)
    constraints: tuple[str, ...] = ()
    seed: int | None = None
    # Scene choices that are not poses (Move Rope's push that curves the rope), by the family's SceneParam names:
    # stated here, so that a scene is its spec (Family.stated fills in what a spec leaves out).
    params: dict[str, float] = field(default_factory=dict)
    # Where robots stand when the task starts, by robot: its joint positions in the plan's order [rad, m]; a robot
    # not named starts at home. A controller states where its robots are; the plan's first motion starts there.
    start: dict[str, tuple[float, ...]] = field(default_factory=dict)
    # The fractions of every joint's velocity and acceleration limits the plan's timing may use, in (0, 1].
    scaling: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        # One float per value, whether it came as 12 or 12.0 (the identity key hashes it); its repr round-trips.
        object.__setattr__(self, "params", {k: float(v) for k, v in sorted(self.params.items())})
        object.__setattr__(self, "start", {r: tuple(round(float(v), 6) for v in q)
                                           for r, q in sorted(self.start.items())})
        object.__setattr__(self, "scaling", tuple(float(v) for v in self.scaling))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "family": self.family,
            "objects": {k: v.to_dict() for k, v in self.objects.items()},
        }
        if self.obstacles:
            out["obstacles"] = {k: v.to_dict() for k, v in self.obstacles.items()}
        if self.constraints:
            out["constraints"] = list(self.constraints)
        if self.params:
            out["params"] = dict(self.params)
        if self.start:
            out["start_state"] = {r: list(q) for r, q in self.start.items()}
        if self.scaling != (1.0, 1.0):  # by the API's names, so that a returned spec can be posted again
            out["max_velocity_scaling_factor"], out["max_acceleration_scaling_factor"] = self.scaling
        if self.seed is not None:
            out["scene_seed"] = self.seed
        return out

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> TaskSpec:
        return cls(
            family=raw["family"],
            objects={k: ObjectPose.from_dict(v) for k, v in raw["objects"].items()},
            obstacles={k: ObjectPose.from_dict(v) for k, v in raw.get("obstacles", {}).items()},
            constraints=tuple(raw.get("constraints", ())),
            seed=raw.get("scene_seed"),
            params=dict(raw.get("params", {})),
            start={r: tuple(q) for r, q in raw.get("start_state", {}).items()},
            scaling=(raw.get("max_velocity_scaling_factor", 1.0), raw.get("max_acceleration_scaling_factor", 1.0)),
        )
