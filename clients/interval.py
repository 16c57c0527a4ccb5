"""The 95 % interval of a success rate, for every report that states one: Wilson's score interval, which keeps
inside [0, 1] and stays honest at 0 or n successes and at the small n of a bench run (Wilson 1927,
https://doi.org/10.1080/01621459.1927.10502953)."""

from __future__ import annotations

import math
from typing import Any

Z95 = 1.959964  # the standard normal's 97.5th percentile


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
