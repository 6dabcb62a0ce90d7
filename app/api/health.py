"""Liveness (``/healthz``: the process answers) and readiness (``/readyz``: the database does)."""

from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import JSONResponse
from starlette.concurrency import run_in_threadpool

from app.api.problems import problem_response
from app.deps import SettingsDep
from app.store.db import ping

router = APIRouter(tags=["health"])


@router.get("/healthz", summary="Process is alive")
async def healthz() -> dict[str, str]:
    return {"status": "ok"}


@router.get("/readyz", summary="Database is reachable",
            responses={503: {"description": "database unreachable"}})
async def readyz(settings: SettingsDep) -> JSONResponse:
    if await run_in_threadpool(ping, str(settings.database_url)):
        return JSONResponse({"status": "ready", "database": "ok"})
    return problem_response(503, "The database is not reachable.", type_name="not-ready")
