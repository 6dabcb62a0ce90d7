"""Derivative estimates against independent numbers.

* Clarke, Gedling & Hine (1983) regressions, as printed in the reference README §3 and as
  implemented in Fossen's ``clarke83`` (github.com/cybergalactic/PythonVehicleSimulator,
  src/python_vehicle_simulator/models.py, which uses the same eight formulas with
  S = pi (T/L)^2): evaluated here in exact rational arithmetic from the coefficient table, so
  a wrong coefficient, sign or ratio in simcore shows up.
* The paper's printed m' (Table 1) and the README's checked C ~ +1e-6 and slow time constant
  ~ 170 s for the Table 1 ship with rho = 1000.
"""

from __future__ import annotations

import math
from fractions import Fraction as F

import pytest

import simcore
from simcore.derivatives import clarke_1983, rudder_derivatives

# name: list of (coefficient, term) with term one of "1", "CbB/T", "B/T", "(B/T)^2", "B/L",
# "(B/L)^2", "T/L"; derivative = -S * sum(coefficient * term)
CLARKE_TABLE = {
    "Yv": [(F(1), "1"), (F(40, 100), "CbB/T")],
    "Yr": [(F(-1, 2), "1"), (F(22, 10), "B/L"), (F(-8, 100), "B/T")],
    "Nv": [(F(1, 2), "1"), (F(24, 10), "T/L")],
    "Nr": [(F(1, 4), "1"), (F(39, 1000), "B/T"), (F(-56, 100), "B/L")],
    "Yvdot": [(F(1), "1"), (F(16, 100), "CbB/T"), (F(-51, 10), "(B/L)^2")],
    "Yrdot": [(F(67, 100), "B/L"), (F(-33, 10000), "(B/T)^2")],
    "Nvdot": [(F(11, 10), "B/L"), (F(-41, 1000), "B/T")],
    "Nrdot": [(F(1, 12), "1"), (F(17, 1000), "CbB/T"), (F(-33, 100), "B/L")],
}


def exact_clarke(length: F, beam: F, draught: F, cb: F) -> dict[str, float]:
    terms = {"1": F(1), "CbB/T": cb * beam / draught, "B/T": beam / draught,
             "(B/T)^2": (beam / draught) ** 2, "B/L": beam / length,
             "(B/L)^2": (beam / length) ** 2, "T/L": draught / length}
    s_over_pi = (draught / length) ** 2
    return {name: -math.pi * float(s_over_pi * sum(c * terms[t] for c, t in row))
            for name, row in CLARKE_TABLE.items()}


@pytest.mark.parametrize(("length", "beam", "draught", "cb"), [
    ("82.8", "12.85", "3.4", "0.485"),    # paper Table 1
    ("320", "58", "20.8", "0.81"),        # KVLCC2-like tanker
    ("175", "25.4", "8.5", "0.572"),      # S175 container ship
])
def test_clarke_matches_exact_evaluation_of_the_table(length: str, beam: str, draught: str,
                                                      cb: str) -> None:
    expected = exact_clarke(F(length), F(beam), F(draught), F(cb))
    got = clarke_1983(float(length), float(beam), float(draught), float(cb))
    for name, value in expected.items():
        assert got[name] == pytest.approx(value, rel=1e-13), name


def test_paper_ship_clarke_values_by_hand() -> None:
    """Yv for Table 1 worked by hand: S = pi (3.4/82.8)^2 = 5.2973e-3,
    1 + 0.4 * 0.485 * 12.85/3.4 = 1.73321 -> Yv = -9.1813e-3 (the contract's example -0.0092)."""
    model = simcore.estimate({"preset": "paper-table1"})
    assert model["derivatives"]["Yv"] == pytest.approx(-9.1813e-3, rel=1e-4)


def test_rudder_lift_slope_is_per_degree() -> None:
    # 5.83 / 82.8^2 * 0.024 * 180/pi = 1.16934e-3 ; N'delta = -0.5 * Y'delta
    got = rudder_derivatives(82.8, 5.83, 0.024, -0.5)
    assert got["Ydelta"] == pytest.approx(5.83 / 82.8**2 * 0.024 * 57.29577951308232, rel=1e-14)
    assert got["Ydelta"] == pytest.approx(1.16934e-3, rel=1e-5)
    assert got["Ndelta"] == -0.5 * got["Ydelta"]


def test_printed_m_prime_reproduced_with_rho_1000() -> None:
    model = simcore.estimate({"preset": "paper-table1-rho1000"})
    assert model["m_prime"] == pytest.approx(0.006209312, abs=5e-10)
    as_printed_rho = simcore.estimate({"preset": "paper-table1"})
    assert as_printed_rho["m_prime"] == pytest.approx(0.006209312 * 1000 / 1025, rel=1e-7)


def test_marginal_stability_of_paper_ship_as_checked_in_reference() -> None:
    model = simcore.estimate({"preset": "paper-table1-rho1000"}, speed_kn=25)
    assert 0.0 < model["stability_C"] < 2e-6
    assert model["nomoto"]["T1_s"] == pytest.approx(170.0, rel=0.05)


def test_inertia_and_overrides() -> None:
    ship = {"preset": "paper-table1", "derivatives": {"Nr": -0.002, "Ydelta": 0.001}}
    model = simcore.estimate(ship)
    assert model["derivatives"]["Nr"] == -0.002
    assert model["derivatives"]["Ydelta"] == 0.001
    assert model["derivative_sources"]["Nr"] == "request"
    assert model["derivative_sources"]["Yv"] == "clarke1983"
    # I'z = m' ((k/L)^2 + x'G^2)
    m = model["m_prime"]
    assert model["Iz_prime"] == pytest.approx(m * (0.25**2 + (-3.276 / 82.8) ** 2), rel=1e-14)
    xg = model["xG_prime"]
    d = model["derivatives"]
    c = d["Yv"] * (d["Nr"] - m * xg) - d["Nv"] * (d["Yr"] - m)
    assert model["stability_C"] == pytest.approx(c, rel=1e-14)


def test_nomoto_indices_consistent_with_steady_turn() -> None:
    model = simcore.estimate({"preset": "paper-table1"}, speed_kn=25)
    ship = simcore.presets.get_preset("paper-table1")
    result = simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "spiral", "speed_kn": 25, "rudder_angles_deg": [-5.0, 5.0]}})
    # K (1/s) per radian equals the steady yaw rate gain in (deg/s)/deg
    assert result["metrics"]["yaw_rate_gain_deg_s_per_deg"] == pytest.approx(
        model["nomoto"]["K_per_s"], rel=1e-12)
    n = model["nomoto"]
    assert n["T_s"] == pytest.approx(n["T1_s"] + n["T2_s"] - n["T3_s"], rel=1e-12)
    eig = model["eigenvalues_prime"]
    tl = model["length_over_speed_s"]
    assert sorted([-1 / e[0] * tl for e in eig]) == pytest.approx(
        sorted([n["T1_s"], n["T2_s"]]), rel=1e-12)
