"""Pull-out: an unstable ship's divergence is shown (stopped where the model's range is left),
and a pull-out that ends before the yaw rate decays says so."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import simcore
from simcore import limits


def pullout(overrides: dict[str, float], **manoeuvre: Any) -> dict[str, Any]:
    ship = {**simcore.presets.get_preset("paper-table1"), "derivatives": overrides}
    return simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "pullout", "speed_kn": 25, "rudder_deg": -10, **manoeuvre}})


def r_prime(result: dict[str, Any]) -> np.ndarray:
    k = result["model"]["speed_m_s"] / result["model"]["length_m"]
    return np.radians(np.asarray(result["series"]["r_deg_s"])) / k


@pytest.mark.parametrize("overrides", [
    pytest.param({"Nv": -0.01}, id="C<0"),
    pytest.param({"Yv": 0.004, "Nr": 0.0006, "Nv": 0.0}, id="C>0-trace>0"),
])
@pytest.mark.parametrize("rudder", [-35.0, -2.5])
def test_unstable_pullout_shows_the_divergence_until_the_range_is_left(
        overrides: dict[str, float], rudder: float) -> None:
    result = pullout(overrides, rudder_deg=rudder)  # was refused ("|r'| = 71 ... no meaning")
    assert result["model"]["directionally_stable"] is False
    metrics = result["metrics"]
    assert metrics["yaw_rate_ratio"] > 1.0  # the yaw rate grows with the rudder amidships
    r = np.abs(r_prime(result))
    # It stops exactly where |r'| leaves the linear range, and stays inside until then.
    assert r[-1] == pytest.approx(limits.LINEAR_RANGE_R_PRIME, rel=1e-6)
    assert np.all(r[:-1] <= limits.LINEAR_RANGE_R_PRIME * (1 + 1e-9))
    (warning,) = [w for w in result["warnings"] if w.startswith("Pull-out of a directionally")]
    assert "manoeuvre.duration_s" in warning and "leaves the model's range" in warning
    assert math.isclose(float(warning.split("t = ")[1].split(" s")[0]), metrics["duration_s"],
                        rel_tol=1e-3)


def test_stable_pullout_ending_before_the_yaw_rate_decays_says_so() -> None:
    short = pullout({}, duration_s=60)
    assert abs(short["metrics"]["yaw_rate_ratio"]) > 0.01
    assert any("before the yaw rate decayed" in w and "duration_s = 60 s" in w
               for w in short["warnings"])
    default = pullout({})
    assert abs(default["metrics"]["yaw_rate_ratio"]) < 0.01
    assert not any("before the yaw rate decayed" in w for w in default["warnings"])


def test_pullout_hitting_the_duration_cap_says_so() -> None:
    # At 0.1 kn the slow time constant is about 7 h, so 5 T1 is beyond the 3 h cap.
    result = pullout({}, speed_kn=0.1, rudder_deg=-2)
    assert result["metrics"]["duration_s"] == limits.DURATION_CAP_S
    assert any("duration cap" in w and "before the yaw rate decayed" in w
               for w in result["warnings"])
