"""Any well-typed request either runs (finite JSON) or raises InvalidRequest: nothing else."""

from __future__ import annotations

import json
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

import simcore

KINDS = ["turning_circle", "zigzag", "pullout", "spiral", "initial_turning"]


@st.composite
def requests(draw: Any) -> dict[str, Any]:
    ship: dict[str, Any] = {"preset": "paper-table1"}
    if draw(st.booleans()):
        ship["derivatives"] = {
            name: draw(st.floats(-0.02, 0.02)) for name in draw(
                st.lists(st.sampled_from(["Yv", "Yr", "Nv", "Nr", "Ydelta", "Ndelta"]),
                         max_size=3, unique=True))}
    man: dict[str, Any] = {"kind": draw(st.sampled_from(KINDS)),
                           "speed_kn": draw(st.floats(0.5, 60.0)),
                           "rudder_deg": draw(st.sampled_from([-35.0, -10.0, 1.0, 20.0, 45.0])),
                           "duration_s": draw(st.sampled_from([None, 5.0, 300.0]))}
    if draw(st.booleans()):
        man["rudder_rate_deg_s"] = draw(st.floats(0.5, 20.0))
    if man["kind"] == "zigzag":
        man["heading_deg"] = draw(st.sampled_from([5.0, 10.0, 20.0]))
    req: dict[str, Any] = {"ship": ship, "manoeuvre": man}
    if draw(st.booleans()):
        req["solver"] = {"method": "fixed_step", "dt_s": draw(st.sampled_from([0.5, 5.0])),
                         "scheme": draw(st.sampled_from(["euler", "rk4"]))}
    return req


@settings(max_examples=60, deadline=None)
@given(requests())
def test_runs_or_refuses_with_field_errors(request: dict[str, Any]) -> None:
    try:
        result = simcore.simulate(request)
    except simcore.InvalidRequest as exc:
        assert exc.errors and all(e["loc"] and e["msg"] for e in exc.errors)
        return
    json.dumps(result, allow_nan=False)  # finite numbers or null only
