"""A snapshot of a twin's state that family rules, success tests and prompts read (no MuJoCo needed)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ObjectState:
    position: np.ndarray  # (3,) body origin in the world [m]
    quat: np.ndarray  # (4,) w, x, y, z
    touching: frozenset[str]  # names of the bodies (objects, fixed bodies, agents) it is in contact with


@dataclass(frozen=True)
class SceneState:
    objects: dict[str, ObjectState]
    held: dict[str, str | None]  # agent -> the object its gripper holds
    ee: dict[str, tuple[np.ndarray, np.ndarray]]  # agent -> end-effector position and orientation

    def holder(self, obj: str) -> str | None:
        for agent, held in self.held.items():
            if held == obj:
                return agent
        return None
