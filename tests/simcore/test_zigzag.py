"""Zig-zag: a hand-checked first-order case and solve_ivp with switching for coupled ships."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import simcore

from .reference import RAD, matrices, rhs


def nomoto_ship() -> dict[str, Any]:
    """A ship whose yaw is decoupled from sway: r obeys T dr/dt + r = K delta exactly.

    With x_G = 0, Y'rdot = N'vdot = 0, Y'r = m' and N'v = 0 both matrices of Eq. 4 are
    diagonal, so the yaw equation is first order with T = (I'z - N'rdot) / (-N'r) (L/U units)
    and steady r' = -N'delta delta / N'r.
    """
    ship = simcore.presets.get_preset("paper-table1")
    ship["xcg_m"] = 0.0
    m_prime = simcore.estimate(ship)["m_prime"]
    ship["derivatives"] = {"Yrdot": 0.0, "Nvdot": 0.0, "Yr": m_prime, "Nv": 0.0}
    return ship


def hand_overshoots(a: float, t_c: float, psi_s: float) -> dict[str, float]:
    """First and second overshoot of a first-order yaw (a = K delta > 0 in rad/s, T = t_c).

    Derived by hand: from rest with rudder +delta, psi(t) = a (t - T (1 - e^(-t/T))).
    Execute 2 at psi = psi_s (root t2), yaw rate r2 = a (1 - e^(-t2/T)). With -delta,
    r = -a + (r2 + a) e^(-tau/T), zero at tau1 = T ln((r2 + a)/a), where the heading is
    psi_s + T r2 - a tau1: first overshoot = T r2 - a tau1. From that peak (r = 0) with
    -delta: psi = psi_1 - a (tau - T (1 - e^(-tau/T))); execute 3 at psi = -psi_s (root tau3),
    r3 = -a (1 - e^(-tau3/T)); with +delta, r = a + (r3 - a) e^(-s/T), zero at
    s* = T ln((a - r3)/a), heading -psi_s + a s* + T r3: second overshoot = -a s* - T r3.
    """
    t2 = brentq(lambda t: a * (t - t_c * (1 - math.exp(-t / t_c))) - psi_s, 1e-9, 1e6,
                xtol=1e-15, rtol=1e-15)
    r2 = a * (1 - math.exp(-t2 / t_c))
    tau1 = t_c * math.log((r2 + a) / a)
    os1 = t_c * r2 - a * tau1
    psi1 = psi_s + os1
    tau3 = brentq(lambda t: psi1 - a * (t - t_c * (1 - math.exp(-t / t_c))) + psi_s, 1e-9,
                  1e6, xtol=1e-15, rtol=1e-15)
    r3 = -a * (1 - math.exp(-tau3 / t_c))
    s_star = t_c * math.log((a - r3) / a)
    os2 = -a * s_star - t_c * r3
    return {"first": os1 / RAD, "second": os2 / RAD, "t2": t2, "t_os1": t2 + tau1,
            "t3": t2 + tau1 + tau3, "t_os2": t2 + tau1 + tau3 + s_star}


@pytest.mark.parametrize(("rudder_deg", "heading_deg"), [(-10.0, 10.0), (-20.0, 20.0),
                                                         (15.0, 5.0)])
def test_first_order_zigzag_matches_hand_derivation(rudder_deg: float,
                                                    heading_deg: float) -> None:
    ship = nomoto_ship()
    result = simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "zigzag", "speed_kn": 12.0, "rudder_deg": rudder_deg,
        "heading_deg": heading_deg}})
    model = result["model"]
    d = model["derivatives"]
    k = model["speed_m_s"] / model["length_m"]
    t_c = (model["Iz_prime"] - d["Nrdot"]) / (-d["Nr"]) / k
    a = abs(k * (-d["Ndelta"] / d["Nr"]) * rudder_deg * RAD)
    hand = hand_overshoots(a, t_c, heading_deg * RAD)
    m = result["metrics"]
    assert m["first_overshoot_deg"] == pytest.approx(hand["first"], rel=1e-9)
    assert m["second_overshoot_deg"] == pytest.approx(hand["second"], rel=1e-9)
    assert m["time_to_second_execute_s"] == pytest.approx(hand["t2"], rel=1e-10)
    assert m["time_to_first_overshoot_s"] == pytest.approx(hand["t_os1"], rel=1e-10)
    assert m["time_to_third_execute_s"] == pytest.approx(hand["t3"], rel=1e-10)
    assert m["time_to_second_overshoot_s"] == pytest.approx(hand["t_os2"], rel=1e-10)


def zigzag_reference(model: dict[str, Any], rudder_deg: float, heading_deg: float,
                     rate_deg_s: float | None, sign: float) -> dict[str, float]:
    """Zig-zag of the same equations by solve_ivp, switching at terminal heading events."""
    mat = matrices(model)
    delta, psi_s = rudder_deg * RAD, heading_deg * RAD
    rate = None if rate_deg_s is None else rate_deg_s * RAD
    state = np.zeros(5)
    t = 0.0
    current = 0.0 if rate is not None else delta
    out: dict[str, float] = {}
    plan = [(delta, sign, "execute_2"), (-delta, -sign, "execute_3"), (delta, None, None)]
    for stage, (target, trig_sign, name) in enumerate(plan):
        start, from_angle = t, current
        t_ramp = 0.0 if rate is None else abs(target - from_angle) / rate

        def rudder(tt: float, start: float = start, a0: float = from_angle,
                   target: float = target, t_ramp: float = t_ramp) -> float:
            if t_ramp == 0.0 or tt - start >= t_ramp:
                return target
            return a0 + (target - a0) * (tt - start) / t_ramp

        f = rhs(mat, rudder)
        if t_ramp > 0.0:
            sol = solve_ivp(f, (t, t + t_ramp), state, method="DOP853", rtol=1e-12, atol=1e-14)
            state, t = sol.y[:, -1], t + t_ramp
        current = target
        # overshoot of the previous swing: yaw-rate zero after this stage's start
        events = []
        if stage >= 1:
            def r_zero(tt: float, s: np.ndarray) -> float:
                return s[1]
            events.append(r_zero)
        if trig_sign is not None:
            def trig(tt: float, s: np.ndarray, ts: float = trig_sign) -> float:
                return ts * s[2] - psi_s
            trig.terminal = True  # type: ignore[attr-defined]
            trig.direction = 1  # type: ignore[attr-defined]
            events.append(trig)
        else:
            events[0].terminal = True  # type: ignore[attr-defined]
        sol = solve_ivp(f, (t, t + 2000.0), state, method="DOP853", rtol=1e-12, atol=1e-14,
                        events=events)
        if stage >= 1:
            t_os, s_os = sol.t_events[0][0], sol.y_events[0][0]
            key = "first" if stage == 1 else "second"
            out[key] = (abs(s_os[2]) - psi_s) / RAD
            out[f"t_os_{key}"] = t_os
        if trig_sign is not None:
            out[name] = sol.t_events[-1][0]
        state, t = sol.y[:, -1], sol.t[-1]
    return out


@pytest.mark.parametrize(("rudder_deg", "heading_deg", "rate"), [
    (10.0, 10.0, None), (-10.0, 10.0, 2.3), (20.0, 20.0, 2.3), (-20.0, 20.0, None)])
def test_zigzag_matches_solve_ivp_with_switching(rudder_deg: float, heading_deg: float,
                                                 rate: float | None) -> None:
    ship = simcore.presets.get_preset("paper-table1")
    result = simcore.simulate({"ship": ship, "manoeuvre": {
        "kind": "zigzag", "speed_kn": 15.0, "rudder_deg": rudder_deg,
        "heading_deg": heading_deg, "rudder_rate_deg_s": rate}})
    sign = 1.0 if rudder_deg < 0 else -1.0  # negative rudder turns to starboard
    ref = zigzag_reference(result["model"], rudder_deg, heading_deg, rate, sign)
    m = result["metrics"]
    assert m["first_overshoot_deg"] == pytest.approx(ref["first"], rel=1e-7)
    assert m["second_overshoot_deg"] == pytest.approx(ref["second"], rel=1e-7)
    assert m["time_to_second_execute_s"] == pytest.approx(ref["execute_2"], rel=1e-8)
    assert m["time_to_third_execute_s"] == pytest.approx(ref["execute_3"], rel=1e-8)
    assert m["time_to_second_overshoot_s"] == pytest.approx(ref["t_os_second"], rel=1e-8)


def test_zigzag_rudder_series_switches(paper_request: dict[str, Any]) -> None:
    paper_request["manoeuvre"] = {"kind": "zigzag", "speed_kn": 15, "rudder_deg": 10,
                                  "heading_deg": 10, "rudder_rate_deg_s": 2.3}
    result = simcore.simulate(paper_request)
    rudder = result["series"]["rudder_deg"]
    assert max(rudder) == pytest.approx(10.0)
    assert min(rudder) == pytest.approx(-10.0)
    assert len(result["criteria"]) == 2
    lu = 82.8 / (15 * 1852 / 3600)
    assert result["criteria"][0]["limit"] == pytest.approx(
        simcore.criteria.first_overshoot_limit_10_deg(lu))
