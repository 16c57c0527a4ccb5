"""The dashboard, rendered by headless Chromium: its numbers are those of /v1/cache/stats; its chart, planning
times, entry pictures (rendered by a worker) and last tasks are those of the tasks run."""

from __future__ import annotations

import json
import re
import time
from html import unescape

import httpx

from devtools.servers import chromium_dump_dom, chromium_screenshot
from service.dashboard import ROWS, SMALL, _fmt, _percentile_text
from service.public import Percentiles

PNG = b"\x89PNG\r\n\x1a\n"


def _picture(c, entry_id: str, timeout_s: float = 90) -> bytes:  # noqa: ANN001
    """The entry's thumbnail once a worker has drawn it (asking for the dashboard asks for the picture)."""
    deadline = time.monotonic() + timeout_s
    while True:
        assert c.get("/dashboard").status_code == 200
        r = c.get(f"/dashboard/thumbnails/{entry_id}.png")
        if r.status_code == 200:
            return r.content
        assert r.status_code == 404 and time.monotonic() < deadline, r.text
        time.sleep(0.5)


def test_dashboard_renders_the_stats_in_chromium(embedded, tmp_path) -> None:
    with embedded.client() as c:
        tasks = []
        for _ in range(2):  # a new task, then the same one again: a miss and a hit
            done = c.post("/v1/tasks", params={"wait": 60}, json={"family": "pack_grocery", "scene_seed": 2}).json()
            assert done["status"] == "succeeded", done
            tasks.append(done)
        stats = c.get("/v1/cache/stats").json()
        top = stats["top_entries"]["pack_grocery"][0]["id"]
        picture = _picture(c, top)
        assert picture[:8] == PNG and len(picture) > 2000  # a drawn scene, not an empty image
        assert c.get("/dashboard/thumbnails/0123abcd.png").status_code == 404
        assert c.get("/dashboard/thumbnails/not-hex!.png").status_code == 422
    dom = chromium_dump_dom(f"{embedded.url}/dashboard?key={embedded.submit_key}")  # kept in a cookie, redirected
    found = re.findall(r'<td(?: class="l")? data-family="([^"]+)" data-field="([^"]+)">([^<]*)(?:<br><svg.*?</svg>)?'
                       r'</td>', dom)
    cells = {(f, k): unescape(v) for f, k, v in found}
    assert "<h1>MeCo task cache</h1>" in dom
    for family, st in stats["families"].items():
        for field, _ in ROWS:
            want = st["prompt_tokens"] + st["completion_tokens"] if field == "tokens" else st[field]
            assert cells[(family, field)] == _fmt(want), (family, field)
        tops = [int(v) for f, k, v in found if f == family and k == "top_frequency"]
        assert tops == [e["frequency"] for e in stats["top_entries"][family]], family
    pack = stats["families"]["pack_grocery"]
    assert pack["hits"] >= 1 and cells[("pack_grocery", "hits")] == str(pack["hits"])
    # The chart: this minute's (or these minutes') hits and misses of the two tasks.
    rates = [float(r) for r in re.findall(r'<circle class="rate" data-minute="\d+" data-hit-rate="([^"]+)"',
                                           dom.split('data-family="pack_grocery" data-points=')[1].split("</svg>")[0])]
    assert rates and all(0 <= r <= 1 for r in rates) and max(rates) > 0
    # Planning time by source, as the stats give it.
    for src, p in pack["planning_time_s"].items():
        got = re.search(rf'data-family="pack_grocery" data-source="{re.escape(src)}" data-field="p50">([^<]*)<', dom)
        assert got and got.group(1) == _fmt(p["p50"]), src
        if p["count"] == 1:  # one task: its own time, not a bucket's reading
            assert p["exact"] and p["p50"] == p["p95"] > 0, src
            one = re.search(rf'data-family="pack_grocery" data-source="{re.escape(src)}" data-field="p95">([^<]*)<',
                            dom)
            assert one and one.group(1) == _fmt(p["p95"]), src
    assert any(p["count"] == 1 for p in pack["planning_time_s"].values())
    assert dom.count(">hit rate</th>") == 1  # one row: the rate and its bar
    # The top entry's picture is shown; the last tasks carry their source, and the miss says why.
    assert f'<img class="thumb" data-entry="{top}" src="/dashboard/thumbnails/{top}.png"' in dom
    for t in tasks:
        assert re.search(rf'data-task="{t["id"]}" data-field="source">{re.escape(t["source"])}<', dom), t["source"]
    miss, hit = tasks
    assert miss["reference_task"] is None and re.search(rf'data-task="{miss["id"]}" data-field="why">[^<]+<', dom)
    assert re.search(rf'data-task="{hit["id"]}" data-field="reference">{hit["reference_task"][:12]}<', dom)
    shot = tmp_path / "dashboard.png"
    chromium_screenshot(f"{embedded.url}/dashboard?key={embedded.submit_key}", str(shot))
    assert shot.read_bytes()[:8] == PNG
    # Without a key the page and the stats give the numbers, not the cell's contents: no id, no picture.
    anyone = httpx.get(f"{embedded.url}/dashboard")
    assert anyone.status_code == 200 and 'id="families"' in anyone.text and 'id="locked"' in anyone.text
    for t in tasks:
        assert t["id"][:12] not in anyone.text
    assert top[:12] not in anyone.text and "/dashboard/thumbnails/" not in anyone.text
    assert httpx.get(f"{embedded.url}/dashboard/thumbnails/{top}.png").status_code == 401
    bare = httpx.get(f"{embedded.url}/v1/cache/stats").json()
    assert bare["top_entries"] == {} and bare["families"] == stats["families"]
    assert top not in json.dumps(bare)
    assert httpx.get(f"{embedded.url}/dashboard", params={"key": "meco_not-a-key"}).status_code == 401


def test_numbers_read_as_people_read_them() -> None:
    assert (_fmt(997915), _fmt(1234.5), _fmt(0.25), _fmt(None)) == ("997,915", "1,234.5", "0.25", "-")
    few = Percentiles(count=SMALL - 1, p50=1.5, p95=6.25)  # a p95 of 19 tasks would be a bucket's guess
    assert (_percentile_text(few, "p50"), _percentile_text(few, "p95")) == ("1.5", f"n < {SMALL}")
    assert _percentile_text(Percentiles(count=SMALL, p50=1.5, p95=6.25), "p95") == "6.25"
