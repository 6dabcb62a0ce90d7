"""JSON responses encoded with orjson: a run's series (~45 KB of floats) encodes about ten times
faster than with the standard library, which is most of a POST's CPU time after the simulation."""

from __future__ import annotations

from typing import Any

import orjson
from fastapi.responses import JSONResponse


class FastJSONResponse(JSONResponse):
    def render(self, content: Any) -> bytes:
        # orjson writes NaN/inf as null, which is what JSON clients can read.
        return orjson.dumps(content)
