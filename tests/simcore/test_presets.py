"""Presets: every Table 1 input, listing, copies."""

from __future__ import annotations

import pytest

import simcore

TABLE_1 = {
    "length_m": 82.8, "beam_m": 12.85, "draught_m": 3.4, "block_coefficient": 0.485,
    "mass_t": 1762.4, "xcg_m": -3.276, "water_density_kg_m3": 1025.0,
    "rudder_area_m2": 5.83, "rudder_lift_slope_per_deg": 0.024,
}


def test_paper_table1_has_every_table_1_input() -> None:
    ship = simcore.presets.get_preset("paper-table1")
    for key, value in TABLE_1.items():
        assert ship[key] == value, key
    assert ship["radius_of_gyration_ratio"] == 0.25
    assert ship["rudder_x_ratio"] == -0.5
    assert ship["preset"] == "paper-table1"


def test_list_presets_and_copies() -> None:
    names = [p["name"] for p in simcore.presets.list_presets()]
    assert names[0] == "paper-table1" and "paper-table1-rho1000" in names
    for p in simcore.presets.list_presets():
        assert p["title"] and p["description"]
    a = simcore.presets.get_preset("paper-table1")
    a["length_m"] = 1.0
    assert simcore.presets.get_preset("paper-table1")["length_m"] == 82.8


def test_unknown_preset() -> None:
    with pytest.raises(simcore.InvalidRequest) as info:
        simcore.presets.get_preset("nope")
    assert info.value.errors[0]["loc"] == ["ship", "preset"]


def test_explicit_field_overrides_preset() -> None:
    model = simcore.estimate({"preset": "paper-table1", "water_density_kg_m3": 1000.0})
    assert model["m_prime"] == pytest.approx(0.006209312, abs=5e-10)


def test_paper_manoeuvre() -> None:
    assert simcore.presets.PAPER_MANOEUVRE["speed_kn"] == 25.0
    assert simcore.presets.PAPER_MANOEUVRE["rudder_deg"] == -35.0
