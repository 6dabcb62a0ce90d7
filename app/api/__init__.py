"""JSON API (``/api/v1``), health endpoints and their error handling."""

from __future__ import annotations

from fastapi import FastAPI

from app.api import health


def install(app: FastAPI) -> None:
    app.include_router(health.router)
    # Domain routers are added as they exist; each is a small module with one router.
    from app.api import routers

    for router in routers.all_routers():
        app.include_router(router)
