"""Warnings a student can act on, in plain words."""

from __future__ import annotations

import math

from . import limits
from .derivatives import LinearModel


def stability_warnings(model: LinearModel, slow_time_constant_s: float | None,
                       length_over_speed_s: float | None) -> list[str]:
    c = model.stability_C
    if c <= 0.0:
        return [
            f"The ship is directionally unstable: C = {c:.3e} <= 0. The linear model then has "
            "no steady turn (r keeps growing), so the steady turning radius is not defined and "
            "the results depend on the duration. Check the derivatives, or make the ship more "
            "stable (more rudder/skeg area aft, a longer or slimmer hull)."
        ]
    if slow_time_constant_s is not None and length_over_speed_s is not None:
        prime = slow_time_constant_s / length_over_speed_s
        if prime > 20.0:
            return [
                f"The ship is only marginally stable: C = {c:.3e}, slow time constant "
                f"T1 = {slow_time_constant_s:.0f} s ({prime:.0f} L/U). A small change of any "
                "derivative can make it unstable, and it takes long to settle into a steady turn."
            ]
    return []


def linear_range_warning(peak_v_prime: float, peak_r_prime: float,
                         rudder_deg: float | None) -> list[str]:
    """Warn when |v'| or |r'| leave the range where linear derivatives are credible."""
    vt, rt = limits.LINEAR_RANGE_V_PRIME, limits.LINEAR_RANGE_R_PRIME
    if peak_v_prime <= vt and peak_r_prime <= rt:
        return []
    parts = []
    if peak_v_prime > vt:
        beta = math.degrees(math.atan(peak_v_prime))
        parts.append(f"|v'| reaches {peak_v_prime:.3g} (drift angle about {beta:.0f} deg; "
                     f"threshold {vt:g})")
    if peak_r_prime > rt:
        parts.append(f"|r'| reaches {peak_r_prime:.3g} (turning radius about "
                     f"{1.0 / peak_r_prime:.2g} L; threshold {rt:g}, i.e. 3.3 L)")
    advice = ""
    if rudder_deg:
        # The response from a straight course is proportional to the rudder angle.
        scale = min(vt / max(peak_v_prime, 1e-300), rt / max(peak_r_prime, 1e-300))
        advice = (f" For this ship about {abs(rudder_deg) * scale:.1f} deg of rudder stays "
                  "inside the range.")
    return [
        "This run is outside the linear range of the model: " + "; ".join(parts) + ". The linear "
        "derivatives come from small-motion captive tests (Clarke 1983) and ignore the "
        "nonlinear cross-flow drag that dominates at larger drift angles and tighter turns, so "
        "the real ship would turn on a much larger circle; read these numbers as qualitative."
        + advice
    ]
