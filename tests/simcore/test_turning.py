"""Turning circle: the exact solution against independent answers."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st

import simcore

from .reference import steady_state, turning_reference

METRICS = ("advance_m", "transfer_m", "tactical_diameter_m", "time_to_90_deg_s",
           "time_to_180_deg_s", "time_to_360_deg_s", "max_transverse_m", "min_transverse_m")


@st.composite
def stable_ships(draw: Any) -> dict[str, Any]:
    length = draw(st.floats(20.0, 300.0))
    beam = length * draw(st.floats(0.12, 0.20))
    draught = beam * draw(st.floats(0.25, 0.5))
    cb = draw(st.floats(0.5, 0.85))
    ship = {
        "length_m": length, "beam_m": beam, "draught_m": draught, "block_coefficient": cb,
        "mass_t": 1.025 * cb * length * beam * draught * draw(st.floats(0.97, 1.03)),
        "xcg_m": length * draw(st.floats(-0.03, 0.03)),
        "radius_of_gyration_ratio": draw(st.floats(0.22, 0.27)),
        "rudder_area_m2": length * draught * draw(st.floats(0.012, 0.03)),
        "rudder_lift_slope_per_deg": draw(st.floats(0.015, 0.04)),
    }
    model = simcore.estimate(ship)
    assume(model["stability_C"] > 0.0)
    return ship


def relative_close(a: float, b: float, rel: float, floor: float) -> bool:
    return abs(a - b) <= rel * max(abs(b), floor)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(ship=stable_ships(), rudder=st.floats(5.0, 35.0), port=st.booleans(),
       speed=st.floats(5.0, 25.0),
       rate=st.one_of(st.none(), st.floats(1.0, 10.0)))
def test_turning_metrics_match_tight_solve_ivp(ship: dict[str, Any], rudder: float, port: bool,
                                               speed: float, rate: float | None) -> None:
    rudder_deg = rudder if port else -rudder
    note(repr(ship))
    request = {"ship": ship, "manoeuvre": {"kind": "turning_circle", "speed_kn": speed,
                                           "rudder_deg": rudder_deg, "rudder_rate_deg_s": rate}}
    try:
        result = simcore.simulate(request)
    except simcore.InvalidRequest as exc:  # a ship too sluggish to turn 360 deg in the cap
        assume(exc.errors[0]["type"] != "duration_cap")
        raise
    m = result["metrics"]
    sign = math.copysign(1.0, result["series"]["psi_deg"][-1])
    ref = turning_reference(result["model"], rudder_deg, rate, m["duration_s"], sign)
    length = ship["length_m"]
    for key in METRICS:
        # Distances near zero (the kick) are compared against 1e-3 L instead of themselves.
        floor = 1e-3 * length if key.endswith("_m") else 0.0
        assert relative_close(m[key], ref[key], 1e-6, floor), (key, m[key], ref[key])
    assert relative_close(result["series"]["x_m"][-1], ref["x_end_m"], 1e-6, length)
    assert relative_close(result["series"]["y_m"][-1], ref["y_end_m"], 1e-6, length)


def test_paper_case_matches_solve_ivp(paper_request: dict[str, Any]) -> None:
    result = simcore.simulate(paper_request)
    m = result["metrics"]
    ref = turning_reference(result["model"], -35.0, None, m["duration_s"], 1.0)
    for key in METRICS:
        assert relative_close(m[key], ref[key], 1e-8, 1e-3 * 82.8), (key, m[key], ref[key])


def test_steady_turn_closed_form_matches_simulated_steady_state(
        paper_request: dict[str, Any]) -> None:
    """Run long enough for the transient to die (40 slow time constants)."""
    for rudder_deg in (-35.0, -10.0, 5.0):
        request = copy.deepcopy(paper_request)
        model = simcore.estimate(request["ship"], 25)
        t_end = 40.0 * model["nomoto"]["T1_s"]
        request["manoeuvre"].update(rudder_deg=rudder_deg, duration_s=t_end)
        result = simcore.simulate(request)
        v_ss, r_ss = steady_state(result["model"], rudder_deg)
        k = result["model"]["speed_m_s"] / result["model"]["length_m"]
        r_end = result["series"]["r_deg_s"][-1]
        v_end = result["series"]["v_m_s"][-1]
        # closed form (numpy solve of D z = b delta) vs the simulated end state
        assert r_end == pytest.approx(math.degrees(r_ss * k), rel=1e-9)
        assert v_end == pytest.approx(v_ss * result["model"]["speed_m_s"], rel=1e-9)
        # and vs simcore's own closed-form metric
        assert result["metrics"]["steady_yaw_rate_deg_s"] == pytest.approx(r_end, rel=1e-9)
        radius = result["model"]["length_m"] * math.sqrt(1 + v_ss**2) / abs(r_ss)
        assert result["metrics"]["steady_turning_radius_m"] == pytest.approx(radius, rel=1e-9)


def test_sign_conventions(paper_request: dict[str, Any]) -> None:
    """Negative rudder -> starboard turn: psi grows, y > 0; the kick goes to port first."""
    result = simcore.simulate(paper_request)
    s = result["series"]
    assert s["psi_deg"][-1] > 360.0
    assert result["metrics"]["max_transverse_m"] > 100.0
    assert result["metrics"]["min_transverse_m"] < 0.0
    mirrored = copy.deepcopy(paper_request)
    mirrored["manoeuvre"]["rudder_deg"] = 35
    other = simcore.simulate(mirrored)
    assert other["series"]["psi_deg"][-1] < -360.0
    assert other["metrics"]["advance_m"] == pytest.approx(result["metrics"]["advance_m"],
                                                          rel=1e-12)
    assert other["metrics"]["min_transverse_m"] == pytest.approx(
        -result["metrics"]["max_transverse_m"], rel=1e-12)


def test_response_shape_and_paper_warning(paper_request: dict[str, Any]) -> None:
    result = simcore.simulate(paper_request)
    assert set(result) >= {"metrics", "criteria", "warnings", "model", "series", "version"}
    for key in ("advance_m", "transfer_m", "tactical_diameter_m", "tactical_diameter_over_length",
                "steady_turning_radius_m", "max_transverse_m", "min_transverse_m",
                "time_to_90_deg_s", "time_to_180_deg_s", "time_to_360_deg_s"):
        assert isinstance(result["metrics"][key], float), key
    for key in ("Yv", "Yr", "Nv", "Nr", "Yvdot", "Yrdot", "Nvdot", "Nrdot", "Ydelta", "Ndelta"):
        assert key in result["model"]["derivatives"]
    for key in ("name", "length_m", "speed_m_s", "m_prime", "Iz_prime", "xG_prime",
                "stability_C"):
        assert key in result["model"]
    series = result["series"]
    assert set(series) == {"t_s", "x_m", "y_m", "psi_deg", "r_deg_s", "v_m_s", "rudder_deg"}
    assert len(series["t_s"]) == simcore.limits.DEFAULT_SERIES_POINTS
    assert all(len(col) == len(series["t_s"]) for col in series.values())
    assert any("linear range" in w for w in result["warnings"])
    assert result["version"] == simcore.__version__
    assert result["metrics"]["tactical_diameter_over_length"] == pytest.approx(
        result["metrics"]["tactical_diameter_m"] / 82.8, rel=1e-15)


def test_deterministic(paper_request: dict[str, Any]) -> None:
    assert simcore.simulate(paper_request) == simcore.simulate(copy.deepcopy(paper_request))


def test_series_resolution_and_omission(paper_request: dict[str, Any]) -> None:
    paper_request["output"] = {"series_dt_s": 0.5}
    result = simcore.simulate(paper_request)
    t = result["series"]["t_s"]
    assert t[1] - t[0] == pytest.approx(0.5)
    assert t[-1] == pytest.approx(result["metrics"]["duration_s"])
    paper_request["output"] = {"include_series": False}
    assert simcore.simulate(paper_request)["series"]["t_s"] == []


def test_explicit_short_duration_gives_null_and_warning(paper_request: dict[str, Any]) -> None:
    paper_request["manoeuvre"]["duration_s"] = 25.0
    result = simcore.simulate(paper_request)
    assert result["metrics"]["time_to_90_deg_s"] is not None
    assert result["metrics"]["time_to_360_deg_s"] is None
    assert result["metrics"]["tactical_diameter_m"] is None
    assert any("did not reach" in w for w in result["warnings"])


def test_cap_before_360_is_an_error() -> None:
    ship = simcore.presets.get_preset("paper-table1")
    with pytest.raises(simcore.InvalidRequest) as info:
        simcore.simulate({"ship": ship, "manoeuvre": {
            "kind": "turning_circle", "speed_kn": 0.05, "rudder_deg": -0.2}})
    assert info.value.errors[0]["type"] == "duration_cap"
    assert info.value.errors[0]["loc"] == ["manoeuvre", "rudder_deg"]


@pytest.mark.parametrize("rate", [None, 1.0])
def test_nearly_neutral_ship_with_ramp_matches_solve_ivp(rate: float | None) -> None:
    """C ~ 1.6e-9 (slow pole -1e-4 L/U): the corner case that broke the A^-2 ramp solution."""
    length, beam = 20.0, 2.4
    draught = 0.6
    ship = {"length_m": length, "beam_m": beam, "draught_m": draught, "block_coefficient": 0.85,
            "mass_t": 1.025 * 0.85 * length * beam * draught * 1.03, "xcg_m": 0.6,
            "radius_of_gyration_ratio": 0.22, "rudder_area_m2": length * draught * 0.03,
            "rudder_lift_slope_per_deg": 0.015}
    result = simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "turning_circle", "speed_kn": 5.0, "rudder_deg": -5.0,
        "rudder_rate_deg_s": rate}})
    assert 0 < result["model"]["stability_C"] < 1e-8
    m = result["metrics"]
    ref = turning_reference(result["model"], -5.0, rate, m["duration_s"], 1.0)
    for key in METRICS:
        floor = 1e-3 * length if key.endswith("_m") else 0.0
        assert relative_close(m[key], ref[key], 1e-8, floor), (key, m[key], ref[key])
