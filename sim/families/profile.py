"""What the offline LLM stand-in needs to know of a family: the mistakes an LLM makes there (by the names of
the stand-in's generic mistake makers, with the data they need) and its error model."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from sim.plan import Point


@dataclass(frozen=True)
class ErrorModel:
    error_rate: float  # chance that a plan without feedback in its prompt has a mistake
    fix_rate: float  # chance that a plan answering feedback is the correct one


@dataclass(frozen=True)
class StandinProfile:
    """The mistakes are kinds the stand-in's library makes (worker/standin/mistakes.py), tried in a seeded
    random order; `wrong_targets`, `walls`, `early_releases` and `forbidden` are the family's data some of them
    need."""

    errors: ErrorModel = ErrorModel(0.5, 0.5)
    mistakes: tuple[str, ...] = ("missing_line",)
    # wrong_target: object -> targets an LLM may wrongly give it (another object's goal)
    wrong_targets: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    # wall_collision: agent -> the box (lowest, highest corner) [m, world] a PATH point is moved into
    walls: Mapping[str, tuple[Point, Point]] = field(default_factory=dict)
    # early_release: object -> (verb, target) of the release an LLM may issue before the object is held
    early_releases: Mapping[str, tuple[str, str | None]] = field(default_factory=dict)
    # forbidden_actor: agent -> objects its prompt says it can reach but the rules forbid it (facts 7.1, quirk 5)
    forbidden: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
