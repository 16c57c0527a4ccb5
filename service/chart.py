"""The dashboard's chart, drawn as inline SVG on the server (no script, no CDN): per minute, a family's hit rate
as a line over its tokens saved as bars."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Protocol

WIDTH, HEIGHT = 520, 170
LEFT, RIGHT, TOP, BOTTOM = 44, 64, 12, 26  # margins [px]


class Minute(Protocol):
    @property
    def minute(self) -> int: ...

    @property
    def tokens_saved(self) -> int: ...

    @property
    def hit_rate(self) -> float | None: ...


def _clock(minute: int) -> str:
    return time.strftime("%H:%M", time.gmtime(minute * 60))


def chart(family: str, points: Sequence[Minute]) -> str:
    """One family's series; an empty chart says so."""
    head = (f'<svg class="chart" data-family="{family}" data-points="{len(points)}" width="{WIDTH}" '
            f'height="{HEIGHT}" viewBox="0 0 {WIDTH} {HEIGHT}" role="img" aria-label="{family}: hit rate and '
            f'tokens saved per minute">')
    if not points:
        return f'{head}<text x="{WIDTH / 2}" y="{HEIGHT / 2}" text-anchor="middle" class="muted">no finished ' \
               f'tasks yet</text></svg>'
    w, h = WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM
    first = points[0].minute
    step = w / (points[-1].minute - first + 1)  # the time axis to scale: a quiet minute keeps its place
    most = max(1, max(p.tokens_saved for p in points))
    parts = [head, f'<rect class="plot" x="{LEFT}" y="{TOP}" width="{w}" height="{h}"/>']
    for frac in (0.0, 0.5, 1.0):
        y = TOP + h * (1 - frac)
        parts.append(f'<line class="grid" x1="{LEFT}" x2="{LEFT + w}" y1="{y:.1f}" y2="{y:.1f}"/>'
                     f'<text class="axis" x="{LEFT - 4}" y="{y + 4:.1f}" text-anchor="end">{frac:.0%}</text>'
                     f'<text class="axis tok" x="{LEFT + w + 4}" y="{y + 4:.1f}">{round(most * frac):,}</text>')
    bars: list[str] = []
    lines: list[list[str]] = []  # the hit rate's polylines, each a run of minutes with tasks
    dots: list[str] = []
    before: int | None = None
    for p in points:
        x = LEFT + step * (p.minute - first + 0.5)
        bar = h * p.tokens_saved / most
        bars.append(f'<rect class="saved" data-minute="{p.minute}" data-tokens-saved="{p.tokens_saved}" '
                    f'x="{x - step * 0.35:.1f}" y="{TOP + h - bar:.1f}" width="{step * 0.7:.1f}" height="{bar:.1f}"/>')
        if p.hit_rate is not None:
            y = TOP + h * (1 - p.hit_rate)
            if before is None or p.minute - before > 1:  # a minute without tasks breaks the line
                lines.append([])
            lines[-1].append(f"{x:.1f},{y:.1f}")
            before = p.minute
            dots.append(f'<circle class="rate" data-minute="{p.minute}" data-hit-rate="{p.hit_rate:.4f}" '
                        f'cx="{x:.1f}" cy="{y:.1f}" r="3"><title>{_clock(p.minute)} UTC: hit rate '
                        f'{p.hit_rate:.0%}, {p.tokens_saved:,} tokens saved</title></circle>')
    parts += [*bars, *(f'<polyline class="rate" points="{" ".join(line)}"/>' for line in lines), *dots]
    parts.append(f'<text class="axis" x="{LEFT}" y="{HEIGHT - 8}">{_clock(points[0].minute)}</text>'
                 f'<text class="axis" x="{LEFT + w}" y="{HEIGHT - 8}" text-anchor="end">'
                 f'{_clock(points[-1].minute)} UTC</text></svg>')
    return "".join(parts)
