"""The one exception simcore raises for bad client input."""

from __future__ import annotations

from typing import Any


class InvalidRequest(Exception):
    """Raised for every bad input; ``errors`` lists each problem with its field path.

    Each error is ``{"loc": ["ship", "length_m"], "msg": "readable message", "type": "short_code"}``
    so the API can turn it into RFC 9457 problem details and forms can show the message next to
    the field.
    """

    def __init__(self, errors: list[dict[str, Any]]) -> None:
        self.errors: list[dict[str, Any]] = list(errors)
        super().__init__(self.summary())

    def summary(self) -> str:
        parts = [f"{'.'.join(str(p) for p in e['loc'])}: {e['msg']}" for e in self.errors]
        return "; ".join(parts) if parts else "invalid request"


def field_error(loc: list[str | int], msg: str, type_: str) -> dict[str, Any]:
    return {"loc": list(loc), "msg": msg, "type": type_}
