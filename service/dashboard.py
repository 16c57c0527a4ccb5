"""The operators' page: per family what the cache holds, how often it hits, and what that saved. Rendered
on the server from the same numbers as /v1/cache/stats, and reloaded by the browser every few seconds."""

from __future__ import annotations

from html import escape

from service.public import CacheStats

REFRESH_S = 5
ROWS = (("entries", "cache table entries"), ("k", "k (bound)"), ("global_table", "global table"),
        ("hits", "hits"), ("misses", "misses"), ("hit_rate", "hit rate"), ("llm_calls", "LLM calls"),
        ("tokens", "tokens spent"), ("tokens_saved_estimate", "tokens saved (est.)"),
        ("time_saved_estimate_s", "planning time saved (est.) [s]"))
STYLE = """body{font:15px system-ui,sans-serif;margin:2em;color:#222}table{border-collapse:collapse;margin:1em 0}
td,th{border:1px solid #ccc;padding:.3em .7em;text-align:right}th{background:#f3f3f3}td.l,th.l{text-align:left}
.bar{fill:#3a7bd5}.bg{fill:#e8e8e8}small{color:#666}"""


def _fmt(v: object) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.3f}".rstrip("0").rstrip(".") if v % 1 else f"{v:.0f}"
    return str(v)


def _bar(rate: float | None, width: int = 160) -> str:
    w = round((rate or 0.0) * width)
    return (f'<svg width="{width}" height="14" role="img" aria-label="hit rate"><rect class="bg" width="{width}" '
            f'height="14"/><rect class="bar" width="{w}" height="14"/></svg>')


def render(stats: CacheStats) -> str:
    fams = list(stats.families)
    head = "".join(f'<th>{escape(f)}</th>' for f in fams)
    body = []
    for field, label in ROWS:
        cells = []
        for f in fams:
            st = stats.families[f]
            v = st.prompt_tokens + st.completion_tokens if field == "tokens" else getattr(st, field)
            cells.append(f'<td data-family="{escape(f)}" data-field="{field}">{escape(_fmt(v))}</td>')
        body.append(f'<tr><th class="l">{escape(label)}</th>{"".join(cells)}</tr>')
    bars = "".join(f'<td>{_bar(stats.families[f].hit_rate)}</td>' for f in fams)
    body.append(f'<tr><th class="l">hit rate</th>{bars}</tr>')
    tops = []
    for f in fams:
        rows = "".join(f'<tr><td class="l" data-family="{escape(f)}" data-field="top_id">{escape(e.id[:12])}</td>'
                       f'<td data-family="{escape(f)}" data-field="top_frequency">{e.frequency}</td>'
                       f'<td>{e.steps}</td></tr>' for e in stats.top_entries.get(f, []))
        tops.append(f'<h3>{escape(f)}</h3><table><tr><th class="l">entry</th><th>frequency</th><th>steps</th></tr>'
                    f'{rows or "<tr><td colspan=3>empty</td></tr>"}</table>')
    return (f'<!doctype html><html><head><meta charset="utf-8"><meta http-equiv="refresh" content="{REFRESH_S}">'
            f'<title>MeCo cache</title><style>{STYLE}</style></head><body><h1>MeCo task cache</h1>'
            f'<small>refreshes every {REFRESH_S} s; the numbers are those of /v1/cache/stats</small>'
            f'<table id="families"><tr><th class="l">family</th>{head}</tr>{"".join(body)}</table>'
            f'<h2>Most used entries</h2>{"".join(tops)}</body></html>')
