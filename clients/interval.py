"""The 95 % intervals every report states: a success rate's by Wilson's score interval, which keeps inside
[0, 1] and stays honest at 0 or n successes and at the small n of a bench run (Wilson 1927,
https://doi.org/10.1080/01621459.1927.10502953); a ratio of two methods' means by the percentile bootstrap over
the tasks both ran (Efron and Tibshirani 1993, ch. 13), seeded so that a report reproduces."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

Z95 = 1.959964  # the standard normal's 97.5th percentile
RESAMPLES = 2000  # bootstrap resamples of a ratio's interval


def wilson(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The interval (lo, hi) of successes / n; (0, 1) for no tasks, where nothing is known."""
    if n <= 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def rate_text(successes: int, n: int) -> str:
    """'0.53 [0.35, 0.70] of 30': a rate as a report prints it, with its interval and n."""
    lo, hi = wilson(successes, n)
    return f"{successes / n if n else 0.0:.2f} [{lo:.2f}, {hi:.2f}] of {n}"


def row_rate(row: dict[str, Any]) -> str:
    """A report row's success rate with its interval and n (a row from before intervals: the rate alone)."""
    if "successes" not in row:
        return f"{row['success_rate']:.2f}"
    return rate_text(row["successes"], row["tasks"])


def ratio_interval(ours: Sequence[float], base: Sequence[float], resamples: int = RESAMPLES,
                   seed: int = 0) -> tuple[float, float] | None:
    """The 95 % interval of sum(ours) / sum(base) (a ratio of means), `ours[i]` and `base[i]` measured on the
    same task: resampling tasks, not values, keeps each pair together, so what the tasks share (a hard scene)
    cancels. None where the ratio is undefined in most resamples (the base's values are nearly all 0) or there
    are fewer than two tasks."""
    return paired_interval([(ours, base)], ratio_of_sums, resamples, seed)


def ratio_of_sums(a: np.ndarray, b: np.ndarray) -> float:
    return float(a.sum() / b.sum()) if b.sum() > 0 else math.nan


def paired_interval(strata: Sequence[tuple[Sequence[float], Sequence[float]]],
                    stat: Callable[[np.ndarray, np.ndarray], float], resamples: int = RESAMPLES,
                    seed: int = 0) -> tuple[float, float] | None:
    """The percentile bootstrap's 95 % interval of the mean over strata (a family, a planner) of `stat` of each
    stratum's paired values (ours[i], base[i] on one task), resampling tasks within each stratum. A resample where
    `stat` is undefined (nan) in some stratum is left out; None where most are, or a stratum has under two tasks."""
    pairs = [(np.asarray(a, dtype=float), np.asarray(b, dtype=float)) for a, b in strata]
    for a, b in pairs:
        if a.shape != b.shape or a.ndim != 1:
            raise ValueError(f"paired values need equal lengths, got {a.shape} and {b.shape}")
    if not pairs or min(len(a) for a, _ in pairs) < 2:
        return None
    rng = np.random.default_rng(seed)
    draws = [rng.integers(0, len(a), size=(resamples, len(a))) for a, _ in pairs]
    values = np.array([[stat(a[idx[r]], b[idx[r]]) for (a, b), idx in zip(pairs, draws, strict=True)]
                       for r in range(resamples)]).mean(axis=1)
    ok = ~np.isnan(values)
    if ok.sum() < resamples / 2:
        return None
    lo, hi = np.percentile(values[ok], [2.5, 97.5])
    return float(lo), float(hi)
