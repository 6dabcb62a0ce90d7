"""Application factory.

Each domain package (``app.api``, ``app.web``, ``app.lti``) exposes ``install(app)`` that mounts
its routers, middleware and startup hooks, so this file only wires them together. Run it with
``shiplab serve`` or ``uvicorn --factory app.main:create_app``.
"""

from __future__ import annotations

from fastapi import FastAPI

from app import api, lti, web


def create_app() -> FastAPI:
    app = FastAPI(title="ShipLab", version="1")
    api.install(app)
    web.install(app)
    lti.install(app)
    return app
