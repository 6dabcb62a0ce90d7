"""Prime hydrodynamic derivatives and mass properties of the linear sway-yaw model.

Hull: Clarke, Gedling & Hine (1983), Trans. RINA 125, with S = pi (T/L)^2.
Rudder (textbook form, our choice): Y'_delta = (A_R / L^2) C_L_alpha (C_L_alpha per radian),
N'_delta = x'_R Y'_delta.  Inertia (our choice): I'_z = m' ((k_zz/L)^2 + x'_G^2) about midship.
Any derivative may be overridden by the request (``ship.derivatives``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .request import ShipParticulars


@dataclass(frozen=True)
class HullDerivatives:
    Yv: float
    Yr: float
    Nv: float
    Nr: float
    Yvdot: float
    Yrdot: float
    Nvdot: float
    Nrdot: float
    Ydelta: float
    Ndelta: float

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in _NAMES}


_NAMES = ("Yv", "Yr", "Nv", "Nr", "Yvdot", "Yrdot", "Nvdot", "Nrdot", "Ydelta", "Ndelta")


@dataclass(frozen=True)
class LinearModel:
    """Everything the equations of motion need, in the prime system."""

    derivatives: HullDerivatives
    m_prime: float
    Iz_prime: float
    xG_prime: float
    sources: dict[str, str]

    @property
    def stability_C(self) -> float:
        """C = Y'v (N'r - m'x'G) - N'v (Y'r - m'); C > 0 means directionally stable."""
        d = self.derivatives
        return d.Yv * (d.Nr - self.m_prime * self.xG_prime) - d.Nv * (d.Yr - self.m_prime)


def clarke_1983(length_m: float, beam_m: float, draught_m: float,
                block_coefficient: float) -> dict[str, float]:
    """Clarke, Gedling & Hine (1983) linear hull derivatives (prime, per radian)."""
    t_l = draught_m / length_m
    b_l = beam_m / length_m
    b_t = beam_m / draught_m
    cb = block_coefficient
    s = math.pi * t_l**2
    return {
        "Yv": -s * (1.0 + 0.40 * cb * b_t),
        "Yr": -s * (-0.5 + 2.2 * b_l - 0.080 * b_t),
        "Nv": -s * (0.5 + 2.4 * t_l),
        "Nr": -s * (0.25 + 0.039 * b_t - 0.56 * b_l),
        "Yvdot": -s * (1.0 + 0.16 * cb * b_t - 5.1 * b_l**2),
        "Yrdot": -s * (0.67 * b_l - 0.0033 * b_t**2),
        "Nvdot": -s * (1.1 * b_l - 0.041 * b_t),
        "Nrdot": -s * (1.0 / 12.0 + 0.017 * cb * b_t - 0.33 * b_l),
    }


def rudder_derivatives(length_m: float, rudder_area_m2: float, lift_slope_per_deg: float,
                       rudder_x_ratio: float) -> dict[str, float]:
    """Y'_delta = (A_R/L^2) C_L_alpha with the lift slope converted to per radian."""
    lift_slope_per_rad = lift_slope_per_deg * 180.0 / math.pi
    y_delta = rudder_area_m2 / length_m**2 * lift_slope_per_rad
    return {"Ydelta": y_delta, "Ndelta": rudder_x_ratio * y_delta}


def build_model(ship: ShipParticulars) -> LinearModel:
    """Estimate every derivative, then apply the request's overrides."""
    length = ship.length_m
    estimates = clarke_1983(length, ship.beam_m, ship.draught_m, ship.block_coefficient)
    estimates.update(rudder_derivatives(length, ship.rudder_area_m2,
                                        ship.rudder_lift_slope_per_deg, ship.rudder_x_ratio))
    sources = {k: ("clarke1983" if k not in ("Ydelta", "Ndelta") else "rudder_area_lift_slope")
               for k in estimates}
    for key, value in ship.derivative_overrides.items():
        estimates[key] = value
        sources[key] = "request"
    mass_kg = ship.mass_t * 1000.0
    m_prime = mass_kg / (0.5 * ship.water_density_kg_m3 * length**3)
    xg_prime = ship.xcg_m / length
    iz_prime = m_prime * (ship.radius_of_gyration_ratio**2 + xg_prime**2)
    return LinearModel(HullDerivatives(**estimates), m_prime, iz_prime, xg_prime, sources)
