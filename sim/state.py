"""A snapshot of a twin's state that family rules, success tests and prompts read (no MuJoCo needed)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class ObjectState:
    position: np.ndarray  # (3,) body origin in the world [m]
    quat: np.ndarray  # (4,) w, x, y, z
    touching: frozenset[str]  # names of the bodies (objects, fixed bodies, agents) it is in contact with
    angle: float | None = None  # [rad] a hinged body's joint angle; None for every other body


@dataclass(frozen=True)
class SceneState:
    objects: dict[str, ObjectState]
    held: dict[str, str | None]  # agent -> the object its gripper holds
    ee: dict[str, tuple[np.ndarray, np.ndarray]]  # agent -> end-effector position and orientation
    obstacles: dict[str, ObjectState] = field(default_factory=dict)  # where the task's obstacles stand
    constraints: tuple[str, ...] = ()  # the task's constraints C (Make Sandwich's recipe), for rules and success

    def holder(self, obj: str) -> str | None:
        """The first agent (in agent order) holding `obj`; see `holders` for an object two robots hold."""
        for agent, held in self.held.items():
            if held == obj:
                return agent
        return None

    def holders(self, obj: str) -> tuple[str, ...]:
        return tuple(agent for agent, held in self.held.items() if held == obj)
