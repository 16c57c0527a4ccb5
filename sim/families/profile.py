"""What the offline LLM stand-in needs to know of a family: the mistakes an LLM makes there (by the names of
the stand-in's generic mistake makers, with the data they need) and its error model."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from sim.plan import Point


@dataclass(frozen=True)
class ErrorModel:
    """The stand-in's error model, the same for every prompt (fresh, feedback, continuation): a round's first
    attempt is wrong with `error_rate`; a later one is right with `fix_rate` if the feedback it answers names a
    robot and a reason, else wrong with `error_rate` again ("not complete" tells nothing). A right answer, at
    any attempt, is instead a poor but valid one (a needless step) with `poor_rate`. A wrong answer is, with
    `silent_rate`, one the twin cannot catch: a valid step that is wrong for the task (StandinProfile.silent),
    executed like a right one, so that planning goes on from a worse state."""

    error_rate: float
    fix_rate: float
    poor_rate: float = 0.0
    silent_rate: float = 0.0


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
    # Poor but valid plans (makers that pass validation but add a step, so admission matters), used at poor_rate
    poor: tuple[str, ...] = ()
    # detour: object -> targets a needless but allowed move may take it to (Sort Cubes: the hand-over panels)
    detours: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    # forbidden_actor: agent -> objects its prompt says it can reach but the rules forbid it (facts 7.1, quirk 5)
    forbidden: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    # Mistakes validation does not see (makers that pass validation but leave the task worse off), at silent_rate
    silent: tuple[str, ...] = ()
    # misplaced: object -> places the rules accept for it that are wrong for the task (Sort: a plain panel)
    misplacements: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
