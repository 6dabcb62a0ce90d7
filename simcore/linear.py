"""Exact solution of the linear sway-yaw equations for a piecewise-linear rudder.

In the prime state z = (v', r') with physical time t (s) and rudder delta (rad), paper Eq. 4 is

    M dz/dt' + D z = b delta,   t' = t U / L   =>   dz/dt = A z + B delta,
    A = -(U/L) M^-1 D,  B = (U/L) M^-1 b.

On a piece where delta(t) = delta0 + s (t - t0) the solution is exact and in closed form:

    z(t0 + tau) = alpha + beta tau + Phi(tau) w,  beta = -A^-1 B s,  alpha = A^-1 (beta - B delta0),
    Phi(tau) = exp(A tau) = c(tau) I + s(tau) (A - mu I),  w = z0 - alpha

with mu = tr(A)/2 and omega^2 = mu^2 - det(A) (Putzer's formula for 2x2 matrices):
c = e^(mu tau) cosh(omega tau), s = e^(mu tau) sinh(omega tau)/omega for real distinct eigenvalues,
cos/sin of |omega| tau for a complex pair, c = e^(mu tau), s = tau e^(mu tau) for a repeated one.
The heading is integrated in closed form too: psi = psi0 + (U/L) [alpha_r tau + beta_r tau^2/2 +
((Phi(tau) - I) A^-1 w)_r]. Only x and y need quadrature (``trajectory.py``).

A is singular exactly when C = 0 (neutral stability). That case has no unique steady turn and
the closed form above does not exist; it is refused with a clear error instead (see docs).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .derivatives import LinearModel

FloatArray = NDArray[np.float64]

# Relative size of C below which A counts as singular (C = 0 to rounding).
SINGULAR_RELATIVE_C = 1e-13


class SingularSystem(ValueError):
    """C = 0: the system matrix cannot be inverted."""


@dataclass(frozen=True)
class LinearSystem:
    """dz/dt = A z + B delta in prime state, physical time; ``k`` = U/L converts r' to rad/s."""

    a00: float
    a01: float
    a10: float
    a11: float
    b0: float
    b1: float
    k: float
    speed_m_s: float
    length_m: float
    kind: str  # "real", "complex" or "repeated" eigenvalues
    mu: float
    omega: float  # sqrt(|mu^2 - det|)
    lam1: float  # real case: mu + omega (accurately); else mu
    lam2: float  # real case: mu - omega (accurately); else mu
    det: float
    i00: float  # A^-1
    i01: float
    i10: float
    i11: float

    @property
    def eigenvalues(self) -> tuple[complex, complex]:
        if self.kind == "complex":
            return complex(self.mu, self.omega), complex(self.mu, -self.omega)
        return complex(self.lam1), complex(self.lam2)

    @property
    def rate_scale(self) -> float:
        """Largest eigenvalue modulus (1/s): the fastest time scale of the solution."""
        if self.kind == "complex":
            return math.hypot(self.mu, self.omega)
        return max(abs(self.lam1), abs(self.lam2))

    def steady(self, delta: float) -> tuple[float, float]:
        """Steady (v', r') for a constant rudder: z = -A^-1 B delta."""
        return (-(self.i00 * self.b0 + self.i01 * self.b1) * delta,
                -(self.i10 * self.b0 + self.i11 * self.b1) * delta)

    # -- c(tau), s(tau) -----------------------------------------------------------------------
    def cs(self, tau: FloatArray) -> tuple[FloatArray, FloatArray]:
        with np.errstate(over="ignore", invalid="ignore"):
            if self.kind == "real":
                e1 = np.exp(self.lam1 * tau)
                e2 = np.exp(self.lam2 * tau)
                c = 0.5 * (e1 + e2)
                x = self.omega * tau
                small = x < 0.5
                # Small omega*tau: the difference of exponentials would cancel; use sinh.
                s_small = np.exp(self.mu * tau) * np.sinh(np.minimum(x, 0.5)) / self.omega
                s = np.where(small, s_small, (e1 - e2) / (self.lam1 - self.lam2))
                return c, s
            e = np.exp(self.mu * tau)
            if self.kind == "complex":
                x = self.omega * tau
                return e * np.cos(x), e * np.sin(x) / self.omega
            return e, e * tau

    def cs_scalar(self, tau: float) -> tuple[float, float]:
        if self.kind == "real":
            try:
                e1 = math.exp(self.lam1 * tau)
            except OverflowError:
                e1 = math.inf
            e2 = math.exp(self.lam2 * tau) if self.lam2 * tau < 700 else math.inf
            x = self.omega * tau
            if x < 0.5:
                s = math.exp(self.mu * tau) * math.sinh(x) / self.omega
            else:
                s = (e1 - e2) / (self.lam1 - self.lam2)
            return 0.5 * (e1 + e2), s
        e = math.exp(self.mu * tau) if self.mu * tau < 700 else math.inf
        if self.kind == "complex":
            x = self.omega * tau
            return e * math.cos(x), e * math.sin(x) / self.omega
        return e, e * tau


def build_system(model: LinearModel, speed_m_s: float, length_m: float) -> LinearSystem:
    d = model.derivatives
    m, xg, iz = model.m_prime, model.xG_prime, model.Iz_prime
    m00, m01 = m - d.Yvdot, -(d.Yrdot - m * xg)
    m10, m11 = -(d.Nvdot - m * xg), iz - d.Nrdot
    d00, d01 = -d.Yv, -(d.Yr - m)
    d10, d11 = -d.Nv, -(d.Nr - m * xg)
    det_m = m00 * m11 - m01 * m10
    if not det_m > 0.0 or not math.isfinite(det_m):
        raise SingularSystem("mass matrix M is not positive definite")
    k = speed_m_s / length_m
    # Minv = [[m11, -m01], [-m10, m00]] / det_m ; A = -k Minv D ; B = k Minv b
    n00, n01, n10, n11 = m11 / det_m, -m01 / det_m, -m10 / det_m, m00 / det_m
    a00 = -k * (n00 * d00 + n01 * d10)
    a01 = -k * (n00 * d01 + n01 * d11)
    a10 = -k * (n10 * d00 + n11 * d10)
    a11 = -k * (n10 * d01 + n11 * d11)
    b0 = k * (n00 * d.Ydelta + n01 * d.Ndelta)
    b1 = k * (n10 * d.Ydelta + n11 * d.Ndelta)
    # det(A) = k^2 det(D)/det(M) and det(D) = C: use C to avoid a second cancellation.
    c_stab = model.stability_C
    scale = abs(d.Yv * (d.Nr - m * xg)) + abs(d.Nv * (d.Yr - m))
    if scale == 0.0 or abs(c_stab) <= SINGULAR_RELATIVE_C * scale:
        raise SingularSystem("C = 0")
    det = k * k * c_stab / det_m
    tr = a00 + a11
    mu = 0.5 * tr
    disc = mu * mu - det
    if disc > 0.0:
        omega = math.sqrt(disc)
        # The larger-magnitude root directly, the other from det/root (no cancellation).
        big = mu - omega if mu < 0.0 else mu + omega
        small = det / big
        lam1, lam2 = max(big, small), min(big, small)
        omega = 0.5 * (lam1 - lam2)
        kind = "real"
    elif disc < 0.0:
        omega = math.sqrt(-disc)
        lam1 = lam2 = mu
        kind = "complex"
    else:
        omega = 0.0
        lam1 = lam2 = mu
        kind = "repeated"
    return LinearSystem(
        a00, a01, a10, a11, b0, b1, k, speed_m_s, length_m, kind, mu, omega, lam1, lam2, det,
        a11 / det, -a01 / det, -a10 / det, a00 / det,
    )


# Column layout of the per-segment parameter table.
_T0, _PSI0, _D0, _RATE, _AV, _AR, _BV, _BR, _WV, _WR, _GWV, _GWR, _UR, _GUR = range(14)
_NCOL = 14


class Piecewise:
    """The exact solution over consecutive pieces, each with a linear rudder delta0 + rate*tau.

    Piece j starts at ``starts[j]`` and lasts until the next start (the last one forever).
    """

    def __init__(self, system: LinearSystem) -> None:
        self.system = system
        self.rows: list[tuple[float, ...]] = []
        self.starts: list[float] = []
        self._table: FloatArray | None = None

    # -- construction ----------------------------------------------------------------------
    def add_piece(self, t0: float, v0: float, r0: float, psi0: float,
                  delta0: float, rate: float) -> None:
        sy = self.system
        # beta = -A^-1 B rate ; alpha = A^-1 (beta - B delta0)
        bv, br = sy.b0 * rate, sy.b1 * rate
        beta_v = -(sy.i00 * bv + sy.i01 * br)
        beta_r = -(sy.i10 * bv + sy.i11 * br)
        qv, qr = beta_v - sy.b0 * delta0, beta_r - sy.b1 * delta0
        alpha_v = sy.i00 * qv + sy.i01 * qr
        alpha_r = sy.i10 * qv + sy.i11 * qr
        wv, wr = v0 - alpha_v, r0 - alpha_r
        g00, g11 = sy.a00 - sy.mu, sy.a11 - sy.mu
        gwv = g00 * wv + sy.a01 * wr
        gwr = sy.a10 * wv + g11 * wr
        uv = sy.i00 * wv + sy.i01 * wr
        ur = sy.i10 * wv + sy.i11 * wr
        gur = sy.a10 * uv + g11 * ur
        self.rows.append((t0, psi0, delta0, rate, alpha_v, alpha_r, beta_v, beta_r,
                          wv, wr, gwv, gwr, ur, gur))
        self.starts.append(t0)
        self._table = None

    def continue_with(self, t0: float, delta0: float, rate: float) -> None:
        """Start a new piece at t0 from the exact state of the current solution there."""
        v, r, psi, _ = self.state(t0)
        self.add_piece(t0, v, r, psi, delta0, rate)

    @property
    def table(self) -> FloatArray:
        if self._table is None:
            self._table = np.array(self.rows, dtype=np.float64).reshape(-1, _NCOL)
        return self._table

    # -- scalar evaluation (root finding) ---------------------------------------------------
    def piece_index(self, t: float) -> int:
        return max(bisect.bisect_right(self.starts, t) - 1, 0)

    def state(self, t: float) -> tuple[float, float, float, float]:
        """(v', r', psi [rad], delta [rad]) at time t."""
        p = self.rows[self.piece_index(t)]
        tau = t - p[_T0]
        c, s = self.system.cs_scalar(tau)
        v = p[_AV] + p[_BV] * tau + c * p[_WV] + s * p[_GWV]
        r = p[_AR] + p[_BR] * tau + c * p[_WR] + s * p[_GWR]
        psi = p[_PSI0] + self.system.k * (
            p[_AR] * tau + 0.5 * p[_BR] * tau * tau + (c - 1.0) * p[_UR] + s * p[_GUR])
        return v, r, psi, p[_D0] + p[_RATE] * tau

    def derivatives(self, t: float) -> tuple[float, float, float, float]:
        """(v', r', psi, dv'/dt, dr'/dt) style helper: returns v', r', v'dot, r'dot."""
        v, r, _, delta = self.state(t)
        sy = self.system
        return (v, r, sy.a00 * v + sy.a01 * r + sy.b0 * delta,
                sy.a10 * v + sy.a11 * r + sy.b1 * delta)

    # -- vector evaluation (series, quadrature) ---------------------------------------------
    def evaluate(self, t: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """(v', r', psi, delta) at the times ``t`` (any shape)."""
        table = self.table
        if len(self.starts) == 1:
            p = table[0]
            tau = t - p[_T0]
            c, s = self.system.cs(tau)
            v = p[_AV] + p[_BV] * tau + c * p[_WV] + s * p[_GWV]
            r = p[_AR] + p[_BR] * tau + c * p[_WR] + s * p[_GWR]
            psi = p[_PSI0] + self.system.k * (
                (p[_AR] + 0.5 * p[_BR] * tau) * tau + (c - 1.0) * p[_UR] + s * p[_GUR])
            return v, r, psi, p[_D0] + p[_RATE] * tau
        idx = np.searchsorted(np.asarray(self.starts), t, side="right") - 1
        np.maximum(idx, 0, out=idx)
        q = table[idx]  # (..., 14)
        tau = t - q[..., _T0]
        c, s = self.system.cs(tau)
        v = q[..., _AV] + q[..., _BV] * tau + c * q[..., _WV] + s * q[..., _GWV]
        r = q[..., _AR] + q[..., _BR] * tau + c * q[..., _WR] + s * q[..., _GWR]
        psi = q[..., _PSI0] + self.system.k * (
            (q[..., _AR] + 0.5 * q[..., _BR] * tau) * tau + (c - 1.0) * q[..., _UR]
            + s * q[..., _GUR])
        return v, r, psi, q[..., _D0] + q[..., _RATE] * tau
