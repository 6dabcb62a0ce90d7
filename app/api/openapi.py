"""The OpenAPI schema with this server's own bounds.

Some limits are deployment settings, not physics (``SHIPLAB_MAX_DURATION_S``,
``SHIPLAB_MIN_SERIES_DT_S``): the static models carry simcore's wider ranges, so the schema is
narrowed to the running server's settings when it is first generated.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI

from app.core.config import Settings


def _narrow(schema: dict[str, Any], settings: Settings) -> None:
    components = schema.get("components", {}).get("schemas", {})
    duration = components.get("Manoeuvre", {}).get("properties", {}).get("duration_s")
    for branch in (duration or {}).get("anyOf", []):
        if branch.get("type") == "number":
            branch["maximum"] = min(branch.get("maximum", settings.max_duration_s),
                                    settings.max_duration_s)
    series = components.get("Output", {}).get("properties", {}).get("series_dt_s")
    for branch in (series or {}).get("anyOf", []):
        if branch.get("type") == "number":
            branch.pop("exclusiveMinimum", None)
            branch["minimum"] = settings.min_series_dt_s


def install_server_bounds(app: FastAPI, settings: Settings) -> None:
    generate = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            schema = generate()
            _narrow(schema, settings)
            app.openapi_schema = schema
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
