"""x, y from the exact heading and sway: Gauss-Legendre quadrature on panels.

dx/dt = U (cos psi - v' sin psi), dy/dt = U (sin psi + v' cos psi)  (paper Eq. 5-6, u' = 1).

The panels are the intervals between consecutive output times (series samples, event times and
rudder breakpoints, so that no panel straddles a kink). The rule's order is chosen from the
fastest rate in the solution (eigenvalues and yaw rate) so that the estimated relative error per
panel, const_n (Omega h)^(2n), stays below 1e-14; panels are subdivided only when even 8 points
would not reach it. The nodes and weights are computed once at import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .linear import FloatArray, Piecewise
from .roots import refine

_ORDERS = (2, 3, 4, 5, 6, 8)
_RULES: dict[int, tuple[FloatArray, FloatArray]] = {
    n: tuple(np.polynomial.legendre.leggauss(n)) for n in _ORDERS  # type: ignore[misc]
}
# Error constant of the n-point rule on [a, b]: (b-a)^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^3) f^(2n).
_CONST = {
    n: math.factorial(n) ** 4 / ((2 * n + 1) * math.factorial(2 * n) ** 3) for n in _ORDERS
}
_TOL = 1e-14


def gauss_rule(n: int) -> tuple[FloatArray, FloatArray]:
    """Nodes and weights of the n-point rule on [-1, 1] (n in 2, 3, 4, 5, 6, 8)."""
    return _RULES[n]


def choose_rule(omega_h: float) -> tuple[int, int]:
    """(points n, subdivisions m) so that const_n (Omega h / m)^(2n) <= 1e-14."""
    for n in _ORDERS:
        if _CONST[n] * omega_h ** (2 * n) <= _TOL:
            return n, 1
    m = math.ceil(omega_h / 1.5)
    return 8, m


@dataclass
class TrackIntegral:
    x_m: FloatArray  # at the requested boundaries
    y_m: FloatArray
    nodes: FloatArray  # quadrature nodes (flattened, increasing)
    y_rate: FloatArray  # dy/dt at the nodes
    fine_t: FloatArray  # panel boundaries actually used
    fine_y: FloatArray
    order: int


def integrate_track(pw: Piecewise, boundaries: FloatArray, rate: float) -> TrackIntegral:
    """x, y at each of the sorted ``boundaries`` (boundaries[0] is the start, x = y = 0)."""
    speed = pw.system.speed_m_s
    h = np.diff(boundaries)
    n, m = choose_rule(rate * float(h.max()) if h.size else 0.0)
    if m > 1:
        frac = np.arange(m) / m
        fine = np.concatenate(((boundaries[:-1, None] + h[:, None] * frac).ravel(),
                               boundaries[-1:]))
    else:
        fine = boundaries
    xi, wts = _RULES[n]
    half = 0.5 * np.diff(fine)
    mid = 0.5 * (fine[1:] + fine[:-1])
    nodes = mid[:, None] + half[:, None] * xi
    v, _, psi, _ = pw.evaluate(nodes)
    cp, sp = np.cos(psi), np.sin(psi)
    x_rate = speed * (cp - v * sp)
    y_rate = speed * (sp + v * cp)
    fine_x = np.empty(fine.size)
    fine_y = np.empty(fine.size)
    fine_x[0] = 0.0
    fine_y[0] = 0.0
    np.cumsum((x_rate @ wts) * half, out=fine_x[1:])
    np.cumsum((y_rate @ wts) * half, out=fine_y[1:])
    if m > 1:
        x, y = fine_x[::m], fine_y[::m]
    else:
        x, y = fine_x, fine_y
    return TrackIntegral(x, y, nodes.ravel(), y_rate.ravel(), fine, fine_y, n)


def y_rate_and_slope(pw: Piecewise, t: float) -> tuple[float, float]:
    """dy/dt and d2y/dt2 at t, in closed form."""
    v, r, psi, delta = pw.state(t)
    sy = pw.system
    v_dot = sy.a00 * v + sy.a01 * r + sy.b0 * delta
    psi_dot = sy.k * r
    cp, sp = math.cos(psi), math.sin(psi)
    u = sy.speed_m_s
    return u * (sp + v * cp), u * (cp * psi_dot + v_dot * cp - v * sp * psi_dot)


def transverse_extremes(pw: Piecewise, track: TrackIntegral, t_end: float,
                        y_end: float) -> tuple[float, float]:
    """Signed (max y, min y) over [0, t_end]: endpoints and every root of dy/dt (Newton)."""
    g = track.y_rate
    t_nodes = track.nodes
    sign_change = np.nonzero((g[:-1] * g[1:] < 0.0) | ((g[1:] == 0.0) & (g[:-1] != 0.0)))[0]
    candidates = [0.0, y_end]
    roots: list[float] = []
    for i in sign_change:
        a, b = float(t_nodes[i]), float(t_nodes[i + 1])
        rising = g[i] < 0.0
        sgn = 1.0 if rising else -1.0

        def f(t: float, sgn: float = sgn) -> tuple[float, float]:
            val, slope = y_rate_and_slope(pw, t)
            return sgn * val, sgn * slope

        fa, da = f(a)
        fb, db = f(b)
        roots.append(refine(f, a, fa, da, b, fb, db))
    # Also roots between t = 0 and the first node, or the last node and t_end, are impossible
    # to miss in practice: dy/dt(0) = 0 is the start itself (an endpoint candidate).
    if roots:
        candidates.extend(y_at(pw, track, np.asarray(roots)).tolist())
    return max(candidates), min(candidates)


def y_at(pw: Piecewise, track: TrackIntegral, times: FloatArray) -> FloatArray:
    """y at arbitrary times inside the run: the panel start's value plus one more panel."""
    fine = track.fine_t
    j = np.clip(np.searchsorted(fine, times, side="right") - 1, 0, fine.size - 2)
    a = fine[j]
    xi, wts = _RULES[track.order]
    half = 0.5 * (times - a)
    nodes = (a + half)[:, None] + half[:, None] * xi
    v, _, psi, _ = pw.evaluate(nodes)
    y_rate = pw.system.speed_m_s * (np.sin(psi) + v * np.cos(psi))
    result: FloatArray = track.fine_y[j] + (y_rate @ wts) * half
    return result
