"""``/api/v1/simulations``: create (201 + Location, Idempotency-Key), read, list own runs."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Header, Path, Query
from pydantic import BaseModel, ConfigDict

from app.api.auth import ClientContext, ReaderContext
from app.api.fastjson import FastJSONResponse
from app.api.problems import Problem
from app.api.rate_limit import SimulationRateLimit
from app.api.responses import problems
from app.api.schemas import RunPage, SimulationRequest
from app.services import simulations as service
from app.services.idempotency import IdempotencyMismatch
from app.services.runner import Overloaded, SimulationFailed

router = APIRouter(prefix="/api/v1/simulations", tags=["simulations"],
                   default_response_class=FastJSONResponse)

MAX_ID = 2**31 - 1  # fits every backend's integer column
IDEMPOTENCY_KEY_PATTERN = r"^[\x21-\x7e]{1,255}$"

IdempotencyKeyHeader = Annotated[str | None, Header(
    alias="Idempotency-Key", pattern=IDEMPOTENCY_KEY_PATTERN,
    description="Any unique string (e.g. a UUID). Replaying it with the same body returns the "
                "first run; with another body it is refused (422).")]
RunId = Annotated[int, Path(ge=1, le=MAX_ID, description="run id")]


class SimulationResult(BaseModel):
    """A stored run: ``{"id": …, **simulation response}`` plus the request and creation time."""

    model_config = ConfigDict(extra="allow")
    id: int
    created_at: str
    request: dict[str, Any]
    metrics: dict[str, Any]
    criteria: list[Any]
    warnings: list[Any]
    model: dict[str, Any] | None = None
    series: dict[str, Any] | None = None
    version: str


def translate(exc: Exception) -> Problem | None:
    """Service exceptions → problems (InvalidRequest is handled app-wide)."""
    if isinstance(exc, IdempotencyMismatch):
        return Problem(422, str(exc), type_name="idempotency-key-reused")
    if isinstance(exc, Overloaded):
        return Problem(503, str(exc), type_name="overloaded", headers={"Retry-After": "1"})
    if isinstance(exc, SimulationFailed):
        return Problem(422, f"The simulation failed for these inputs ({exc}).",
                       type_name="simulation-failed")
    return None


@router.post("", status_code=201, summary="Run and store a simulation",
             response_model=None,
             responses={201: {"model": SimulationResult,
                              "headers": {"Location": {"schema": {"type": "string"}}}},
                        **problems(400, 401, 403, 413, 422, 429, 503)})
async def create_simulation(_limit: SimulationRateLimit, body: SimulationRequest,
                            ctx: ClientContext,
                            idempotency_key: IdempotencyKeyHeader = None) -> FastJSONResponse:
    db, client, settings = ctx.db, ctx.client, ctx.settings
    assert client is not None
    try:
        created = await service.create_simulation_result(
            db, owner_id=client.owner.id, request=body.to_simcore(),
            course_id=client.course_id, idempotency_key=idempotency_key, settings=settings)
    except (IdempotencyMismatch, Overloaded, SimulationFailed) as exc:
        raise translate(exc) from exc  # type: ignore[misc]
    headers = {"Location": f"/api/v1/simulations/{created.run_id}"}
    if created.replayed:
        headers["Idempotent-Replayed"] = "true"
    return FastJSONResponse(created.body, status_code=201, headers=headers)


@router.get("/{run_id}", summary="One of your runs (series regenerated)", response_model=None,
            responses={200: {"model": SimulationResult}, **problems(401, 404, 422, 503)})
async def read_simulation(run_id: RunId, ctx: ReaderContext,
                          include_series: bool = True) -> FastJSONResponse:
    db, owner = ctx.db, ctx.reader
    if owner is None:
        raise Problem(404, f"No run {run_id} of yours.", type_name="not-found")
    try:
        body = await service.get_simulation(db, run_id, owner.id, include_series=include_series)
    except (Overloaded, SimulationFailed) as exc:
        raise translate(exc) from exc  # type: ignore[misc]
    if body is None:
        raise Problem(404, f"No run {run_id} of yours.", type_name="not-found")
    return FastJSONResponse(body)


@router.get("", summary="Your runs, newest first", response_model=RunPage,
            responses=problems(401, 422))
async def list_simulations(
    ctx: ReaderContext,
    limit: Annotated[int, Query(ge=1, le=service.MAX_PAGE)] = 20,
    cursor: Annotated[str | None, Query(pattern=service.CURSOR_PATTERN, description="next_cursor "
                                        "of the previous page")] = None,
) -> dict[str, Any]:
    try:
        service.decode_cursor(cursor)
    except ValueError:
        raise Problem(422, "The cursor is not one this server issued.",
                      type_name="validation", errors=[{"loc": ["query", "cursor"],
                      "field": "cursor", "msg": "invalid cursor", "type": "invalid"}]) from None
    if ctx.reader is None:
        return {"items": [], "next_cursor": None}
    return await service.list_simulations_async(ctx.db, ctx.reader.id, limit, cursor)
