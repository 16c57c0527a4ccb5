"""/docs and /redoc render with no network: their scripts and styles come from the service, not a CDN."""

from __future__ import annotations

import httpx

from devtools.servers import chromium_dump_dom


def test_the_api_docs_render_in_chromium_with_the_network_off(embedded) -> None:
    page = httpx.get(f"{embedded.url}/docs").text
    assert "/docs/assets/swagger-ui-bundle.js" in page and "cdn" not in page.lower()
    assert "fonts.googleapis" not in httpx.get(f"{embedded.url}/redoc").text
    dom = chromium_dump_dom(f"{embedded.url}/docs", offline=True)
    assert 'class="swagger-ui"' in dom and "MeCo planning service" in dom
    assert "/v1/tasks" in dom and 'class="opblock' in dom  # the operations, read from /openapi.json
    redoc = chromium_dump_dom(f"{embedded.url}/redoc", offline=True)
    assert "/v1/tasks" in redoc and "MeCo planning service" in redoc
    cdn = chromium_dump_dom("https://cdn.jsdelivr.net/npm/swagger-ui-dist@5/swagger-ui.css", offline=True)
    assert "swagger" not in cdn  # offline means offline: the CDN does not load
