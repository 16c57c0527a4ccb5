"""The dashboard, rendered by headless Chromium: its numbers are those of /v1/cache/stats."""

from __future__ import annotations

import re
from html import unescape

from service.dashboard import ROWS, _fmt
from tests.servers import chromium_dump_dom, chromium_screenshot


def test_dashboard_renders_the_stats_in_chromium(embedded, tmp_path) -> None:
    with embedded.client() as c:
        for _ in range(2):  # a new task, then the same one again: a miss and a hit
            done = c.post("/v1/tasks", params={"wait": 60}, json={"family": "pack_grocery", "scene_seed": 2}).json()
            assert done["status"] == "succeeded", done
        stats = c.get("/v1/cache/stats").json()
    dom = chromium_dump_dom(f"{embedded.url}/dashboard")
    found = re.findall(r'<td(?: class="l")? data-family="([^"]+)" data-field="([^"]+)">([^<]*)</td>', dom)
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
    shot = tmp_path / "dashboard.png"
    chromium_screenshot(f"{embedded.url}/dashboard", str(shot))
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
