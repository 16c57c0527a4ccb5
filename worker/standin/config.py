"""The stand-in's settings; its error model is the family's (Family.standin), calibrated there so that plain
Central LLM planning succeeds about as often as DeepSeek-V3 does in the MeCo paper, unless overridden here."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

from sim.families.profile import ErrorModel
from worker.wire import LATENCY_KEY  # re-exported: the stand-in reports its latency under it

if TYPE_CHECKING:  # the service reads MODEL from here and loads no family (and no MuJoCo)
    from sim.families.family import Family

MODEL = "meco-standin"  # the model name the stand-in answers as
# The latency model: what a DeepSeek-V3 call would take. 60 completion tokens per second is DeepSeek's stated
# generation speed for V3 (release note "Introducing DeepSeek-V3", 2024-12-26: "60 tokens/second, 3x faster than
# V2"); the fixed 1.0 s per call (connection, queueing and reading a prompt of a few thousand tokens before the
# first token) is our choice, not a measurement (no LLM endpoint is reachable here).
LATENCY_FIXED_S = 1.0
LATENCY_PER_TOKEN_S = 1.0 / 60.0
# off: answer at once; model: answer at once and report the modelled latency in `usage` (clients count it as
# LLM time, so planning time means what it would with DeepSeek); sleep: really wait the modelled latency.
LATENCY_MODES = ("off", "model", "sleep")

__all__ = ["LATENCY_KEY", "LATENCY_MODES", "MODEL", "ErrorModel", "StandinConfig", "latency_model"]


def latency_model(mode: str, fixed_s: float = LATENCY_FIXED_S, per_token_s: float = LATENCY_PER_TOKEN_S) -> str:
    """The latency model in words, for reports and the service's backend line."""
    if mode == "off":
        return "no latency model (the stand-in answers at once; planning time has no LLM wait in it)"
    how = "reported and counted as LLM time, not waited" if mode == "model" else "really waited"
    return f"latency model {fixed_s:g} s + {1 / per_token_s:g} completion tokens/s per call ({how})"


@dataclass(frozen=True)
class StandinConfig:
    seed: int = 0
    error_rate: float | None = None  # None: the family's default
    fix_rate: float | None = None
    latency: str = "off"  # one of LATENCY_MODES
    latency_fixed_s: float = LATENCY_FIXED_S  # per call [s]
    latency_per_token_s: float = LATENCY_PER_TOKEN_S  # per completion token [s]
    poor_rate: float | None = None  # None: the family's (or 0 when error_rate or fix_rate is overridden)
    silent_rate: float | None = None  # the same

    def latency_s(self, completion_tokens: int) -> float:
        """The modelled latency of one call (0 when the latency model is off)."""
        if self.latency == "off":
            return 0.0
        return self.latency_fixed_s + self.latency_per_token_s * completion_tokens

    def errors(self, family: Family) -> ErrorModel:
        """The family's error model with the overrides; an overridden error model makes no poor plans and no
        silent mistakes unless their rates are given too (a stand-in that never errs is one that plans like the
        expert; an injected mistake is one validation sees)."""
        base = family.standin.errors
        overridden = self.error_rate is not None or self.fix_rate is not None
        poor = self.poor_rate if self.poor_rate is not None else 0.0 if overridden else base.poor_rate
        silent = self.silent_rate if self.silent_rate is not None else 0.0 if overridden else base.silent_rate
        return ErrorModel(base.error_rate if self.error_rate is None else self.error_rate,
                          base.fix_rate if self.fix_rate is None else self.fix_rate, poor, silent)
