"""Shared helpers for the simcore tests."""

from __future__ import annotations

from typing import Any

import pytest

PAPER_REQUEST: dict[str, Any] = {
    "ship": {"preset": "paper-table1"},
    "manoeuvre": {"kind": "turning_circle", "speed_kn": 25, "rudder_deg": -35},
    "model": "linear",
}


@pytest.fixture
def paper_request() -> dict[str, Any]:
    import copy

    return copy.deepcopy(PAPER_REQUEST)
