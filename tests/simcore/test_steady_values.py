"""Steady (asymptotic) values are named as such and compared like with like."""

from __future__ import annotations

import math
from typing import Any

import pytest

import simcore

PAPER_TURN: dict[str, Any] = {"ship": {"preset": "paper-table1"}, "manoeuvre": {
    "kind": "turning_circle", "speed_kn": 25, "rudder_deg": -35}}


def simulate(**extra: Any) -> dict[str, Any]:
    manoeuvre = {**PAPER_TURN["manoeuvre"], **extra.pop("manoeuvre", {})}
    return simcore.simulate({**PAPER_TURN, "manoeuvre": manoeuvre, **extra})


def asymptotic_warning(result: dict[str, Any]) -> str | None:
    found = [w for w in result["warnings"] if "asymptotic limit" in w]
    return found[0] if found else None


def test_final_radius_is_the_instantaneous_radius_at_the_end_of_the_exact_run() -> None:
    result = simulate()
    series, metrics = result["series"], result["metrics"]
    speed = result["model"]["speed_m_s"]
    v_end = series["v_m_s"][-1] / speed
    r_end = series["r_deg_s"][-1]
    # R = |U_path / r| with U_path = U sqrt(1 + v'^2): from the series' last sample.
    radius = speed * math.sqrt(1 + v_end**2) / abs(math.radians(r_end))
    assert metrics["final_turning_radius_m"] == pytest.approx(radius, rel=1e-9)
    assert metrics["final_turning_radius_m"] == pytest.approx(61.63, abs=0.01)
    assert metrics["steady_turning_radius_m"] == pytest.approx(40.42, abs=0.01)


def test_a_run_ending_far_from_the_steady_turn_says_so() -> None:
    result = simulate()
    warning = asymptotic_warning(result)
    assert warning is not None
    t1 = result["model"]["nomoto"]["T1_s"]
    assert result["metrics"]["duration_s"] < t1  # the run is short against T1 ...
    # ... and the warning says so with the numbers: T1 and the radius at the run's end
    assert f"T1 = {t1:.0f} s" in warning
    assert f"radius of {result['metrics']['final_turning_radius_m']:.4g} m" in warning


def test_a_run_long_enough_to_settle_has_no_such_warning() -> None:
    t1 = simulate()["model"]["nomoto"]["T1_s"]
    settled = simulate(manoeuvre={"rudder_deg": -3, "duration_s": 8 * t1})
    metrics = settled["metrics"]
    assert metrics["final_turning_radius_m"] == pytest.approx(
        metrics["steady_turning_radius_m"], rel=0.05)
    assert asymptotic_warning(settled) is None


@pytest.mark.parametrize("scheme", ["euler", "rk4"])
def test_fixed_step_reports_the_same_quantities_as_the_exact_run(scheme: str) -> None:
    """steady_turning_radius_m is the asymptote in both modes; the radius at the last step is
    final_turning_radius_m, and it converges to the exact final radius (61.6 m, not 40.4 m)."""
    exact = simulate(manoeuvre={"duration_s": 50})["metrics"]
    for dt in (0.5, 0.05):
        fixed = simulate(manoeuvre={"duration_s": 50},
                         solver={"method": "fixed_step", "dt_s": dt, "scheme": scheme})
        metrics = fixed["metrics"]
        assert metrics["steady_turning_radius_m"] == pytest.approx(
            exact["steady_turning_radius_m"], rel=1e-12)
        assert fixed["exact_metrics"]["final_turning_radius_m"] == pytest.approx(
            exact["final_turning_radius_m"], rel=1e-12)
    assert metrics["final_turning_radius_m"] == pytest.approx(exact["final_turning_radius_m"],
                                                              rel=2e-2)
