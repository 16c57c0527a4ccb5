"""The operators' page: per family what the cache holds, how often it hits and what that saved (totals, and per
minute in a chart), planning time by source, the most used entries with a picture of their scene, and the last
tasks with their source and, for a miss, why. Rendered on the server from the same numbers as /v1/cache/stats,
and reloaded by the browser every few seconds."""

from __future__ import annotations

import time
from html import escape

from service.board import Board
from service.chart import chart
from service.public import CacheStats, Percentiles

REFRESH_S = 5
ROWS = (("entries", "cache table entries"), ("k", "k (bound)"), ("global_table", "global table"),
        ("stale", "stale entries"),
        ("hits", "hits"), ("misses", "misses"), ("hit_rate", "hit rate"), ("llm_calls", "LLM calls"),
        ("tokens", "tokens spent"), ("tokens_saved_estimate", "tokens saved (est.)"),
        ("time_saved_estimate_s", "planning time saved (est.) [s]"))
THUMB_W = 120  # [px]
SMALL = 20  # tasks below which a p95 is not shown
STYLE = """body{font:15px system-ui,sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #ccc;padding:.3em .7em;text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}
.bar{fill:#3a7bd5}.bg{fill:#e8e8e8}small{color:#666}.row{display:flex;flex-wrap:wrap;gap:2em}
.plot{fill:#fafafa;stroke:#ddd}.grid{stroke:#e4e4e4}.axis{font-size:11px;fill:#666}.tok{fill:#4a9a5a}
.saved{fill:#9fd3a8}polyline.rate{fill:none;stroke:#3a7bd5;stroke-width:2}circle.rate{fill:#3a7bd5}
.muted{fill:#999}.key{display:inline-block;width:1em;height:.7em;margin:0 .3em 0 1em}.key.rate{background:#3a7bd5}
.key.saved{background:#9fd3a8}td.why{color:#a04000;max-width:28em}td.pending{color:#999}img.thumb{display:block}
h3{margin:.5em 0 0}"""


def _fmt(v: object) -> str:
    """A number as people read it: thousands separated, at most three decimals, "-" for none."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:,.3f}".rstrip("0").rstrip(".") if v % 1 else f"{v:,.0f}"
    if isinstance(v, int):
        return f"{v:,}"
    return str(v)


def _bar(rate: float | None, width: int = 160) -> str:
    w = round((rate or 0.0) * width)
    return (f'<svg width="{width}" height="14" role="img" aria-label="hit rate"><rect class="bg" width="{width}" '
            f'height="14"/><rect class="bar" width="{w}" height="14"/></svg>')


def _families_table(stats: CacheStats) -> str:
    fams = list(stats.families)
    head = "".join(f'<th>{escape(f)}</th>' for f in fams)
    body = []
    for field, label in ROWS:
        cells = []
        for f in fams:
            st = stats.families[f]
            v = st.prompt_tokens + st.completion_tokens if field == "tokens" else getattr(st, field)
            cells.append(f'<td data-family="{escape(f)}" data-field="{field}">{escape(_fmt(v))}</td>')
            if field == "hit_rate":  # the rate and its bar in one row
                cells[-1] = cells[-1][:-len("</td>")] + f'<br>{_bar(v)}</td>'
        body.append(f'<tr><th class="l">{escape(label)}</th>{"".join(cells)}</tr>')
    return f'<table id="families"><tr><th class="l">family</th>{head}</tr>{"".join(body)}</table>'


def _planning_table(stats: CacheStats) -> str:
    rows = []
    for f, st in stats.families.items():
        for src, p in st.planning_time_s.items():
            cells = "".join(f'<td data-family="{escape(f)}" data-source="{escape(src)}" data-field="{k}">'
                            f'{escape(_percentile_text(p, k))}</td>' for k in ("count", "p50", "p95"))
            rows.append(f'<tr><td class="l">{escape(f)}</td><td class="l">{escape(src)}</td>{cells}</tr>')
    return ('<table id="planning"><tr><th class="l">family</th><th class="l">source</th><th>tasks</th>'
            f'<th>p50 [s]</th><th>p95 [s]</th></tr>{"".join(rows) or "<tr><td colspan=5>none yet</td></tr>"}</table>')


def _percentile_text(p: Percentiles, field: str) -> str:
    """A p95 of fewer than SMALL tasks is their slowest, read from a bucket: the page says n instead."""
    if field == "p95" and 1 < p.count < SMALL:
        return f"n < {SMALL}"
    return _fmt(getattr(p, field))


def _picture(entry_id: str, ready: bool) -> str:
    if not ready:
        return f'<td class="pending" data-entry="{escape(entry_id)}">rendering…</td>'
    return (f'<td><img class="thumb" data-entry="{escape(entry_id)}" src="/dashboard/thumbnails/{escape(entry_id)}.png"'
            f' width="{THUMB_W}" alt="scene of entry {escape(entry_id[:12])}"></td>')


def _top_tables(board: Board) -> str:
    tops = []
    for f in board.stats.families:
        rows = "".join(f'<tr>{_picture(e.id, e.id in board.pictures)}'
                       f'<td class="l" data-family="{escape(f)}" data-field="top_id">{escape(e.id[:12])}</td>'
                       f'<td data-family="{escape(f)}" data-field="top_frequency">{e.frequency}'
                       f'{" <span class=pin title=pinned>pinned</span>" if e.pinned else ""}</td>'
                       f'<td>{e.steps}</td></tr>' for e in board.stats.top_entries.get(f, []))
        tops.append(f'<div class="fam"><h3>{escape(f)}</h3><table><tr><th class="l">scene</th><th class="l">entry'
                    f'</th><th>frequency</th><th>steps</th></tr>{rows or "<tr><td colspan=4>empty</td></tr>"}'
                    f'</table></div>')
    return "".join(tops)


def _recent_table(board: Board) -> str:
    rows = []
    for t in board.recent:
        tid = escape(t.id)
        why = (f'<td class="l why" data-task="{tid}" data-field="why">{escape(t.why)}</td>' if t.why is not None
               else f'<td class="l" data-task="{tid}" data-field="reference">'
                    f'{escape(t.reference_task[:12]) if t.reference_task else "-"}</td>')
        rows.append(f'<tr><td class="l">{escape(time.strftime("%H:%M:%S", time.gmtime(t.created_at)))}</td>'
                    f'<td class="l" data-task="{tid}" data-field="id">{escape(t.id[:12])}</td>'
                    f'<td class="l">{escape(t.family)}</td><td class="l">{escape(t.status)}</td>'
                    f'<td class="l" data-task="{tid}" data-field="source">{escape(t.source or "-")}</td>'
                    f'<td>{escape(_fmt(t.planning_time_s))}</td>{why}</tr>')
    return ('<table id="recent"><tr><th class="l">submitted (UTC)</th><th class="l">task</th><th class="l">family'
            '</th><th class="l">status</th><th class="l">source</th><th>planning [s]</th><th class="l">reference, or '
            f'why it missed</th></tr>{"".join(rows) or "<tr><td colspan=7>no tasks yet</td></tr>"}</table>')


def render(board: Board) -> str:
    charts = "".join(f'<div class="fam"><h3>{escape(f)}</h3>{chart(escape(f), pts)}</div>'
                     for f, pts in board.series.items())
    return (f'<!doctype html><html><head><meta charset="utf-8"><meta http-equiv="refresh" content="{REFRESH_S}">'
            f'<title>MeCo cache</title><style>{STYLE}</style></head><body><h1>MeCo task cache</h1>'
            f'<small>refreshes every {REFRESH_S} s; the numbers are those of /v1/cache/stats</small>'
            f'{_families_table(board.stats)}'
            f'<h2>Hit rate and tokens saved per minute</h2><small><span class="key rate"></span> hit rate (left) '
            f'<span class="key saved"></span> tokens saved, estimated (right)</small><div class="row">{charts}</div>'
            f'<h2>Planning time by source</h2>{_planning_table(board.stats)}'
            f'{_details(board)}</body></html>')


def _details(board: Board) -> str:
    if not board.detailed:
        return ('<p id="locked"><small>The most used entries and the last tasks show a cell\'s layouts: open '
                '<code>/dashboard?key=&lt;API key&gt;</code> (a viewer, submit or admin key) to see them.</small></p>')
    return (f'<h2>Most used entries</h2><div class="row">{_top_tables(board)}</div>'
            f'<h2>Last tasks</h2>{_recent_table(board)}')
