"""The fixed-step explicit integrator: first steps by hand, convergence order, warnings."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest

import simcore


def fixed(request: dict[str, Any], dt: float, scheme: str = "euler") -> dict[str, Any]:
    req = copy.deepcopy(request)
    req["solver"] = {"method": "fixed_step", "dt_s": dt, "scheme": scheme}
    return simcore.simulate(req)


def test_first_euler_step_by_hand(paper_request: dict[str, Any]) -> None:
    """From rest, one Euler step of dt: v' = dt B0 delta, r' = dt B1 delta, x = U dt."""
    result = fixed(paper_request, 5.0)
    s = result["series"]
    u = result["model"]["speed_m_s"]
    assert s["t_s"][:2] == [0.0, 5.0]
    assert s["x_m"][1] == pytest.approx(u * 5.0, rel=1e-15)
    assert s["y_m"][1] == 0.0 and s["psi_deg"][1] == 0.0
    from tests.simcore.reference import matrices

    mat = matrices(result["model"])
    import numpy as np

    b = (u / mat.L) * np.linalg.solve(mat.M, mat.b) * math.radians(-35.0)
    assert s["v_m_s"][1] == pytest.approx(5.0 * b[0] * u, rel=1e-12)


@pytest.mark.parametrize(("scheme", "order"), [("euler", 1), ("rk4", 4)])
def test_fixed_step_converges_to_exact_with_its_order(paper_request: dict[str, Any],
                                                      scheme: str, order: int) -> None:
    paper_request["manoeuvre"]["rudder_deg"] = -10.0
    paper_request["manoeuvre"]["duration_s"] = 60.0
    exact = simcore.simulate(paper_request)["series"]
    errors = []
    for dt in (0.1, 0.05):
        s = fixed(paper_request, dt, scheme)["series"]
        errors.append(math.hypot(s["x_m"][-1] - exact["x_m"][-1],
                                 s["y_m"][-1] - exact["y_m"][-1]))
    ratio = errors[0] / errors[1]
    assert ratio == pytest.approx(2.0**order, rel=0.15)


def test_coarse_step_warns_and_reports_exact(paper_request: dict[str, Any]) -> None:
    result = fixed(paper_request, 5.0)
    assert result["solver"] == {"method": "fixed_step", "dt_s": 5.0, "scheme": "euler"}
    assert "exact_metrics" in result
    assert result["exact_metrics"]["tactical_diameter_m"] == pytest.approx(
        simcore.simulate(paper_request)["metrics"]["tactical_diameter_m"], rel=1e-15)
    assert any("stability limit of forward Euler" in w for w in result["warnings"])
    assert any("exact solution gives" in w for w in result["warnings"])
    assert result["metrics"]["tactical_diameter_m"] != pytest.approx(
        result["exact_metrics"]["tactical_diameter_m"], rel=1e-3)


def test_fixed_step_zigzag_and_initial_turning_close_to_exact(
        paper_request: dict[str, Any]) -> None:
    paper_request["manoeuvre"] = {"kind": "zigzag", "speed_kn": 15, "rudder_deg": 10,
                                  "heading_deg": 10}
    result = fixed(paper_request, 0.01, "rk4")
    exact = result["exact_metrics"]
    assert result["metrics"]["first_overshoot_deg"] == pytest.approx(
        exact["first_overshoot_deg"], abs=0.01)
    assert result["metrics"]["time_to_third_execute_s"] == pytest.approx(
        exact["time_to_third_execute_s"], abs=0.02)
    paper_request["manoeuvre"] = {"kind": "initial_turning", "speed_kn": 15}
    result = fixed(paper_request, 0.01, "rk4")
    assert result["metrics"]["distance_travelled_m"] == pytest.approx(
        result["exact_metrics"]["distance_travelled_m"], rel=1e-4)


def test_diverging_step_gives_null_not_inf(paper_request: dict[str, Any]) -> None:
    paper_request["manoeuvre"]["duration_s"] = 3000.0
    result = fixed(paper_request, 30.0)
    for value in result["metrics"].values():
        assert value is None or math.isfinite(value)
    assert any("diverged" in w for w in result["warnings"])
