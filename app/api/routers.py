"""The list of /api/v1 routers (one module per domain)."""

from __future__ import annotations

from fastapi import APIRouter


def all_routers() -> list[APIRouter]:
    from app.api import courses, grade, ships, simulations

    return [simulations.router, ships.router, courses.router, grade.router]
