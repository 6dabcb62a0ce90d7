"""Independent reference: the paper's Eq. 4-8 integrated by scipy's solve_ivp.

Built only from the response's ``model`` block (derivatives, m', I'z, x'G), with the matrices
written out from the paper, not from simcore's closed form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

RAD = math.pi / 180.0


@dataclass
class Matrices:
    M: np.ndarray
    D: np.ndarray
    b: np.ndarray
    U: float
    L: float


def matrices(model: dict[str, Any]) -> Matrices:
    d = model["derivatives"]
    m, iz, xg = model["m_prime"], model["Iz_prime"], model["xG_prime"]
    M = np.array([[m - d["Yvdot"], -(d["Yrdot"] - m * xg)],
                  [-(d["Nvdot"] - m * xg), iz - d["Nrdot"]]])
    D = np.array([[-d["Yv"], -(d["Yr"] - m)], [-d["Nv"], -(d["Nr"] - m * xg)]])
    return Matrices(M, D, np.array([d["Ydelta"], d["Ndelta"]]), model["speed_m_s"],
                    model["length_m"])


def rhs(mat: Matrices, rudder: Any):
    """d/dt of (v', r', psi, x, y) in physical time; rudder(t) in rad."""
    k = mat.U / mat.L
    minv = np.linalg.inv(mat.M)

    def f(t: float, s: np.ndarray) -> list[float]:
        v, r, psi = s[0], s[1], s[2]
        zdot = k * (minv @ (-mat.D @ np.array([v, r]) + mat.b * rudder(t)))
        return [zdot[0], zdot[1], k * r, mat.U * (math.cos(psi) - v * math.sin(psi)),
                mat.U * (math.sin(psi) + v * math.cos(psi))]

    return f


def turning_reference(model: dict[str, Any], rudder_deg: float, rate_deg_s: float | None,
                      t_end: float, sign: float, rtol: float = 1e-11) -> dict[str, float]:
    """Turning-circle metrics of the same equations by solve_ivp with dense event location."""
    mat = matrices(model)
    delta = rudder_deg * RAD
    t_ramp = 0.0 if rate_deg_s is None else abs(rudder_deg) / rate_deg_s

    def rudder(t: float) -> float:
        if t_ramp == 0.0 or t >= t_ramp:
            return delta
        return delta * t / t_ramp

    f = rhs(mat, rudder)
    events = []
    for deg in (90, 180, 360):
        events.append(lambda t, s, deg=deg: sign * s[2] - deg * RAD)
    events.append(lambda t, s: math.sin(s[2]) + s[0] * math.cos(s[2]))  # dy/dt = 0
    # Integrate the ramp and the hold separately so the rudder kink is a step boundary.
    pieces = [(0.0, t_ramp), (t_ramp, t_end)] if 0.0 < t_ramp < t_end else [(0.0, t_end)]
    state = np.zeros(5)
    hits: dict[int, list[tuple[float, np.ndarray]]] = {i: [] for i in range(4)}
    for a, b in pieces:
        sol = solve_ivp(f, (a, b), state, method="DOP853", rtol=rtol,
                        atol=1e-13 * max(1.0, mat.L), events=events)
        for i in range(4):
            hits[i].extend(zip(sol.t_events[i], sol.y_events[i], strict=True))
        state = sol.y[:, -1]
    out: dict[str, float] = {}
    t90, s90 = hits[0][0]
    t180, s180 = hits[1][0]
    out["time_to_90_deg_s"] = t90
    out["advance_m"] = abs(s90[3])
    out["transfer_m"] = abs(s90[4])
    out["time_to_180_deg_s"] = t180
    out["tactical_diameter_m"] = abs(s180[4])
    out["time_to_360_deg_s"] = hits[2][0][0]
    ys = [s[4] for _, s in hits[3]] + [0.0, state[4]]
    out["max_transverse_m"] = max(ys)
    out["min_transverse_m"] = min(ys)
    out["x_end_m"] = state[3]
    out["y_end_m"] = state[4]
    return out


def steady_state(model: dict[str, Any], rudder_deg: float) -> tuple[float, float]:
    """(v', r') of the steady turn: D z = b delta solved by numpy."""
    mat = matrices(model)
    z = np.linalg.solve(mat.D, mat.b * rudder_deg * RAD)
    return float(z[0]), float(z[1])
