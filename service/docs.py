"""The API's documentation pages, /docs (Swagger UI) and /redoc, with their scripts and styles served by the
service itself from fastapi-offline's copies: FastAPI's defaults load them from a CDN, a blank page offline."""

from __future__ import annotations

from pathlib import Path

import fastapi_offline
from fastapi import FastAPI
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

ASSETS = Path(fastapi_offline.__file__).parent / "static"
AT = "/docs/assets"  # where the pages find the files


def serve_docs(app: FastAPI) -> None:
    """/docs, its OAuth2 redirect and /redoc on `app` (made with docs_url and redoc_url None), offline."""
    title = f"{app.title}: API"

    @app.get("/docs", include_in_schema=False)
    def swagger() -> HTMLResponse:
        return get_swagger_ui_html(openapi_url=app.openapi_url or "/openapi.json", title=title,
                                   oauth2_redirect_url="/docs/oauth2-redirect",
                                   swagger_js_url=f"{AT}/swagger-ui-bundle.js",
                                   swagger_css_url=f"{AT}/swagger-ui.css", swagger_favicon_url=f"{AT}/favicon.png")

    @app.get("/docs/oauth2-redirect", include_in_schema=False)
    def oauth2_redirect() -> HTMLResponse:
        return get_swagger_ui_oauth2_redirect_html()

    @app.get("/redoc", include_in_schema=False)
    def redoc() -> HTMLResponse:
        return get_redoc_html(openapi_url=app.openapi_url or "/openapi.json", title=title,
                              redoc_js_url=f"{AT}/redoc.standalone.js", redoc_favicon_url=f"{AT}/favicon.png",
                              with_google_fonts=False)

    app.mount(AT, StaticFiles(directory=ASSETS), name="docs-assets")
