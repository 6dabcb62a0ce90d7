"""IMO MSC.137(76) limits at every band edge of L/U, and pass/fail wiring."""

from __future__ import annotations

import pytest

import simcore
from simcore import criteria

EPS = 1e-9


@pytest.mark.parametrize(("lu", "first", "second"), [
    (0.0, 10.0, 25.0),
    (10.0 - EPS, 10.0, 25.0),
    (10.0, 10.0, 25.0),          # 5 + 10/2 ; 17.5 + 0.75*10: continuous at the lower edge
    (10.0 + EPS, 10.0 + EPS / 2, 25.0 + 0.75 * EPS),
    (20.0, 15.0, 32.5),
    (30.0 - EPS, 20.0 - EPS / 2, 40.0 - 0.75 * EPS),
    (30.0, 20.0, 40.0),          # upper band starts at 30 s
    (30.0 + EPS, 20.0, 40.0),
    (100.0, 20.0, 40.0),
])
def test_zigzag_10_limits_at_band_edges(lu: float, first: float, second: float) -> None:
    assert criteria.first_overshoot_limit_10_deg(lu) == pytest.approx(first, abs=1e-12)
    assert criteria.second_overshoot_limit_10_deg(lu) == pytest.approx(second, abs=1e-12)


def test_band_formula_in_the_middle_is_not_a_constant() -> None:
    assert criteria.first_overshoot_limit_10_deg(12.0) == 11.0
    assert criteria.second_overshoot_limit_10_deg(12.0) == 26.5


def test_turning_criteria_limits_and_pass_fail() -> None:
    items = criteria.turning_criteria({"advance_m": 450.0, "tactical_diameter_m": 500.1},
                                      100.0, -35.0)
    assert [(c["name"], c["limit"], c["passed"]) for c in items] == [
        ("advance", 450.0, True), ("tactical_diameter", 500.0, False)]
    assert [c["status"] for c in items] == ["pass", "fail"]
    assert "reason" not in items[0]


@pytest.mark.parametrize("rudder_deg", [-10.0, 20.0, -34.9])
def test_turning_criteria_below_maximum_rudder_are_not_applicable(rudder_deg: float) -> None:
    """A 10 deg turn of the paper's ship has TD > 5 L, an unstable ship's 10 deg turn has a tiny
    one: neither is an IMO verdict, because IMO tests at the maximum rudder angle."""
    ship = simcore.presets.get_preset("paper-table1")
    result = simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "turning_circle", "speed_kn": 25, "rudder_deg": rudder_deg}})
    items = result["criteria"]
    assert [c["name"] for c in items] == ["advance", "tactical_diameter"]
    for item in items:
        assert item["status"] == "not_applicable" and item["passed"] is False
        assert "maximum rudder angle (35 deg)" in item["reason"]
        assert f"{abs(rudder_deg):g} deg" in item["reason"]
        assert item["value"] is not None  # the measured value is still shown


def test_turning_criteria_apply_at_maximum_rudder_of_the_model_run() -> None:
    ship = simcore.presets.get_preset("paper-table1")
    result = simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "turning_circle", "speed_kn": 25, "rudder_deg": -35}})
    for item in result["criteria"]:
        expected = item["value"] <= item["limit"]
        assert item["status"] == ("pass" if expected else "fail")
        assert item["passed"] is expected and "reason" not in item


def test_missing_value_fails() -> None:
    assert criteria.turning_criteria({}, 100.0, 35.0)[0]["passed"] is False


def test_zigzag_criteria_chosen_by_manoeuvre() -> None:
    m = {"first_overshoot_deg": 12.0, "second_overshoot_deg": 30.0}
    ten = criteria.zigzag_criteria(m, -10.0, 10.0, 200.0, 10.0)  # L/U = 20 s
    assert [(c["limit"], c["passed"]) for c in ten] == [(15.0, True), (32.5, True)]
    twenty = criteria.zigzag_criteria({"first_overshoot_deg": 26.0}, 20.0, 20.0, 200.0, 10.0)
    assert [(c["limit"], c["passed"]) for c in twenty] == [(25.0, False)]
    assert criteria.zigzag_criteria(m, 15.0, 15.0, 200.0, 10.0) == []


def test_initial_turning_criterion_in_simulation() -> None:
    ship = simcore.presets.get_preset("paper-table1")
    result = simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "initial_turning", "speed_kn": 25, "rudder_deg": 10, "heading_deg": 10}})
    (item,) = result["criteria"]
    assert item["limit"] == pytest.approx(2.5 * 82.8)
    assert item["value"] == result["metrics"]["distance_travelled_m"]
    assert item["passed"] is (item["value"] <= item["limit"])


def test_simulated_zigzag_uses_ship_l_over_u() -> None:
    """A ship with L/U = 20 s exactly: the limits are the middle-band formula values."""
    ship = simcore.presets.get_preset("paper-table1")
    speed_kn = 82.8 / 20.0 / (1852.0 / 3600.0)
    result = simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "zigzag", "speed_kn": speed_kn, "rudder_deg": 10, "heading_deg": 10}})
    assert [c["limit"] for c in result["criteria"]] == pytest.approx([15.0, 32.5])
