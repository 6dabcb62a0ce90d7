"""x, y from the exact heading and sway: Gauss-Legendre quadrature on panels.

dx/dt = U (cos psi - v' sin psi), dy/dt = U (sin psi + v' cos psi)  (paper Eq. 5-6, u' = 1).

The panels are the intervals between consecutive output times (series samples, event times and
rudder breakpoints, so that no panel straddles a kink). The rule's order is chosen from the
fastest rate in the solution (eigenvalues and yaw rate) so that the estimated relative error per
panel, const_n (Omega h)^(2n), stays below 5e-13; panels are subdivided only when even 8 points
would not reach it. The nodes and weights are computed once at import.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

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
_TOL = 5e-13


def gauss_rule(n: int) -> tuple[FloatArray, FloatArray]:
    """Nodes and weights of the n-point rule on [-1, 1] (n in 2, 3, 4, 5, 6, 8)."""
    return _RULES[n]


def choose_rule(omega_h: float) -> tuple[int, int]:
    """(points n, subdivisions m) so that const_n (Omega h / m)^(2n) <= 5e-13."""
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
    fine_t: FloatArray  # panel ends actually used
    fine_xy: NDArray[np.complex128]  # x + i y at the panel ends
    order: int


def _track_rate(pw: Piecewise, t: FloatArray) -> NDArray[np.complex128]:
    """dx/dt + i dy/dt = U (1 + i v') e^(i psi) at the times t."""
    v, _, psi, _ = pw.evaluate(t)
    rate: NDArray[np.complex128] = np.exp(1j * psi) * (1.0 + 1j * v)
    rate *= pw.system.speed_m_s
    return rate


def integrate_track(pw: Piecewise, boundaries: FloatArray, rate: float) -> TrackIntegral:
    """x, y at each of the sorted ``boundaries`` (boundaries[0] is the start, x = y = 0)."""
    h = np.diff(boundaries)
    n, m = choose_rule(rate * float(h.max()) if h.size else 0.0)
    if m > 1:
        frac = np.arange(m) / m
        fine = np.concatenate(((boundaries[:-1, None] + h[:, None] * frac).ravel(),
                               boundaries[-1:]))
        half = 0.5 * np.diff(fine)
    else:
        fine = boundaries
        half = 0.5 * h
    xi, wts = _RULES[n]
    nodes = (fine[:-1] + half)[:, None] + half[:, None] * xi
    rate_c = _track_rate(pw, nodes)
    fine_xy = np.empty(fine.size, dtype=np.complex128)
    fine_xy[0] = 0.0
    np.cumsum((rate_c @ wts) * half, out=fine_xy[1:])
    xy = fine_xy[::m] if m > 1 else fine_xy
    return TrackIntegral(xy.real, xy.imag, nodes.ravel(), rate_c.imag.ravel(), fine, fine_xy, n)


def position_at(pw: Piecewise, track: TrackIntegral, times: FloatArray) -> NDArray[np.complex128]:
    """x + i y at arbitrary times inside the run: the panel start's value plus one more panel."""
    fine = track.fine_t
    j = np.clip(np.searchsorted(fine, times, side="right") - 1, 0, fine.size - 2)
    a = fine[j]
    xi, wts = _RULES[track.order]
    half = 0.5 * (times - a)
    nodes = (a + half)[:, None] + half[:, None] * xi
    out: NDArray[np.complex128] = track.fine_xy[j] + (_track_rate(pw, nodes) @ wts) * half
    return out


def y_rate_and_slope(pw: Piecewise, t: float) -> tuple[float, float]:
    """dy/dt and d2y/dt2 at t, in closed form."""
    v, r, psi, delta = pw.state(t)
    sy = pw.system
    v_dot = sy.a00 * v + sy.a01 * r + sy.b0 * delta
    psi_dot = sy.k * r
    cp, sp = math.cos(psi), math.sin(psi)
    u = sy.speed_m_s
    return u * (sp + v * cp), u * (cp * psi_dot + v_dot * cp - v * sp * psi_dot)


def y_rate_roots(pw: Piecewise, track: TrackIntegral) -> list[float]:
    """Every time in the run where dy/dt changes sign (Newton inside node brackets)."""
    g = track.y_rate
    t_nodes = track.nodes
    sign_change = np.nonzero((g[:-1] * g[1:] < 0.0) | ((g[1:] == 0.0) & (g[:-1] != 0.0)))[0]
    roots: list[float] = []
    for i in sign_change.tolist():
        a, b = float(t_nodes[i]), float(t_nodes[i + 1])
        sgn = 1.0 if g[i] < 0.0 else -1.0

        def f(t: float, sgn: float = sgn) -> tuple[float, float]:
            val, slope = y_rate_and_slope(pw, t)
            return sgn * val, sgn * slope

        roots.append(refine(f, a, sgn * float(g[i]), None, b, sgn * float(g[i + 1]), None))
    # dy/dt(0) = 0 is the start itself, an endpoint candidate of the extremes.
    return roots
