"""LTI Dynamic Registration (placeholder, filled below)."""

from __future__ import annotations

from fastapi import APIRouter

router = APIRouter(tags=["lti"])
