"""Movable bodies of a cell that are not free objects a task places: a door or lid on a hinge (facts 7), a tool
welded to a robot from t = 0 (facts 6.1), a cable's end body (facts 3.3). The twin grasps, reports and carries
them like objects; a task's poses never name them."""

from __future__ import annotations

from dataclasses import dataclass

Quat = tuple[float, float, float, float]


@dataclass(frozen=True)
class Hinged:
    """A body with a hinge joint named like it: its state is the joint's angle [rad], `angle` at reset."""

    name: str
    angle: float = 0.0


@dataclass(frozen=True)
class Welded:
    """A body with a free joint named like it, welded to `agent`'s tcp at reset: put at `p_tcp` [m] and
    `quat_tcp` in the tcp frame, the weld active from t = 0 (Sweep's dustpan on Alice)."""

    name: str
    agent: str
    p_tcp: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat_tcp: Quat = (1.0, 0.0, 0.0, 0.0)
    solref: tuple[float, float] | None = None  # the weld's solref (time constant [s], damping ratio); None: MuJoCo's


@dataclass(frozen=True)
class CableEnd:
    """An end body of a cable (a link of a chain, a node of a flex): reported and welded like an object, but
    placed by physics only; the twin never sets its pose and the collision checker does not carry it. `cable`
    names the free object the end belongs to: grasping the end handles the cable (it is ghosted from the robots
    and may move in the step), and the weld holds the end at a point, its orientation free (facts 3.3)."""

    name: str
    cable: str | None = None


Body = Hinged | Welded | CableEnd
