"""app.lti — see app/main.py for how domain packages are installed."""

from __future__ import annotations

from fastapi import APIRouter, FastAPI

router = APIRouter()


def install(app: FastAPI) -> None:
    app.include_router(router)
