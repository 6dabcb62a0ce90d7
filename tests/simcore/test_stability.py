"""Directional stability is judged by both eigenvalues of A (C > 0 and tr(A) < 0), everywhere.

The verdict is checked against numpy's eigenvalues of A = -(U/L) M^-1 D, built here from the
response's own derivatives and mass properties (docs/science.md section 1).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import simcore

STABLE: dict[str, float] = {}
C_POSITIVE_TRACE_POSITIVE = {"Yv": 0.004, "Nr": 0.0006, "Nv": 0.0}  # both eigenvalues > 0
C_NEGATIVE = {"Nv": -0.01}  # a saddle: one eigenvalue > 0

CASES = [pytest.param(STABLE, True, id="stable"),
         pytest.param(C_POSITIVE_TRACE_POSITIVE, False, id="C>0-but-trace>0"),
         pytest.param(C_NEGATIVE, False, id="C<0")]


def ship(overrides: dict[str, float]) -> dict[str, Any]:
    return {**simcore.presets.get_preset("paper-table1"), "derivatives": overrides}


def eigenvalues_of_a(model: dict[str, Any]) -> np.ndarray:
    d, m, xg, iz = (model["derivatives"], model["m_prime"], model["xG_prime"],
                    model["Iz_prime"])
    mass = np.array([[m - d["Yvdot"], -(d["Yrdot"] - m * xg)],
                     [-(d["Nvdot"] - m * xg), iz - d["Nrdot"]]])
    damping = np.array([[-d["Yv"], -(d["Yr"] - m)], [-d["Nv"], -(d["Nr"] - m * xg)]])
    return np.linalg.eigvals(-np.linalg.solve(mass, damping))


def run(overrides: dict[str, float], manoeuvre: dict[str, Any]) -> dict[str, Any]:
    return simcore.simulate({"ship": ship(overrides),
                             "manoeuvre": {"speed_kn": 25, **manoeuvre}})


@pytest.mark.parametrize(("overrides", "stable"), CASES)
def test_verdict_matches_the_eigenvalues(overrides: dict[str, float], stable: bool) -> None:
    result = run(overrides, {"kind": "spiral"})
    model = result["model"]
    eig = eigenvalues_of_a(model)
    assert bool(np.all(eig.real < 0.0)) is stable  # the case is what its name says
    assert model["directionally_stable"] is stable
    assert model["trace_A_prime"] == pytest.approx(float(eig.real.sum()), rel=1e-9)
    unstable_warnings = [w for w in result["warnings"] if "directionally unstable" in w]
    assert bool(unstable_warnings) is not stable
    # The spiral gives a gain (a steady turn that is reached) only for a stable ship.
    assert (result["metrics"]["yaw_rate_gain_deg_s_per_deg"] is not None) is stable


def test_c_positive_with_positive_trace_is_named() -> None:
    result = run(C_POSITIVE_TRACE_POSITIVE, {"kind": "spiral"})
    assert result["model"]["stability_C"] > 0.0
    (first, *_) = result["warnings"]
    assert "C = " in first and "tr(A)" in first and "both eigenvalues" in first


@pytest.mark.parametrize(("overrides", "stable"), CASES)
def test_steady_turn_is_claimed_only_for_a_stable_ship(overrides: dict[str, float],
                                                        stable: bool) -> None:
    result = run(overrides, {"kind": "turning_circle", "rudder_deg": -5, "duration_s": 3})
    metrics = result["metrics"]
    for key in ("steady_turning_radius_m", "steady_yaw_rate_deg_s", "steady_drift_angle_deg"):
        assert (metrics[key] is not None) is stable, key


def test_c_negative_message_names_an_unstable_steady_turn_and_what_changes_c() -> None:
    (first, *_) = run(C_NEGATIVE, {"kind": "spiral"})["warnings"]
    assert "no steady turn" not in first
    assert "unstable" in first and "reverse spiral" in first
    assert "rudder" in first and "does not enter C" in first
    assert "more rudder" not in first


def test_what_changes_c_matches_the_model() -> None:
    """Each named partial derivative of C is checked by changing that input in the model."""
    base = run(C_NEGATIVE, {"kind": "spiral"})["model"]
    c0 = base["stability_C"]
    bumped = run({**C_NEGATIVE, "Nr": base["derivatives"]["Nr"] - 1e-4}, {"kind": "spiral"})
    # dC/dN'r = Y'v < 0: lowering N'r raises C, as the message says ("lower N'r").
    assert bumped["model"]["stability_C"] > c0
    (first, *_) = run(C_NEGATIVE, {"kind": "spiral"})["warnings"]
    assert "lower N'r" in first
    # The rudder area does not change C.
    bigger_rudder = {**ship(C_NEGATIVE), "rudder_area_m2": 20.0}
    other = simcore.simulate({"ship": bigger_rudder,
                              "manoeuvre": {"kind": "spiral", "speed_kn": 25}})
    assert other["model"]["stability_C"] == c0


def test_out_of_model_refusal_without_derivatives_names_the_run_not_ship_derivatives() -> None:
    """G far aft makes the Clarke-estimated ship unstable (C < 0) with no derivative given."""
    unstable_hull = {**simcore.presets.get_preset("paper-table1"), "xcg_m": -10.0}
    with pytest.raises(simcore.InvalidRequest) as info:
        simcore.simulate({"ship": unstable_hull, "manoeuvre": {
            "kind": "turning_circle", "speed_kn": 25, "rudder_deg": -35, "duration_s": 600}})
    (error,) = info.value.errors
    assert error["type"] == "out_of_model"
    assert error["loc"] == ["manoeuvre", "duration_s"]
    assert "ship.derivatives" not in error["msg"] or "or ship.derivatives" in error["msg"]
    assert "does not enter C" in error["msg"]
    # With derivatives in the request, they remain the field to blame.
    with pytest.raises(simcore.InvalidRequest) as info:
        simcore.simulate({"ship": ship(C_NEGATIVE), "manoeuvre": {
            "kind": "turning_circle", "speed_kn": 25, "rudder_deg": -10, "duration_s": 60}})
    assert info.value.errors[0]["loc"] == ["ship", "derivatives"]


def test_a_pole_at_zero_gives_null_time_constants_not_infinity() -> None:
    """Found by the robustness property test: Y'v = 2.2e-308 puts a pole at ~1e-306."""
    import json

    result = simcore.simulate({"ship": ship({"Nv": 0.0, "Yv": 2.2250738585072014e-308}),
                               "manoeuvre": {"kind": "turning_circle", "speed_kn": 0.5,
                                             "rudder_deg": -35.0}})
    json.dumps(result, allow_nan=False)
    assert result["model"]["nomoto"]["T2_s"] is None
