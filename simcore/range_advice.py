"""The largest rudder angle whose run stays inside the linear range, found by rerunning it.

The response is not proportional to the rudder angle over a whole manoeuvre (an automatic run
lasts longer at a small angle, an unstable ship's growth does not scale), so the angle is solved
for: bisection on |rudder| with the same runner, output and thresholds as the run itself.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from . import deadline, limits
from .errors import InvalidRequest

# Bisection stops when the bracket is this narrow (deg); the advice is rounded down to 0.1 deg.
TOLERANCE_DEG = 0.01
ADVICE_STEP_DEG = 0.1

Peaks = Callable[[float], tuple[float, float]]  # rudder angle (deg) -> (peak |v'|, peak |r'|)


def inside_range(peaks: tuple[float, float]) -> bool:
    """The same test as the linear-range warning."""
    return (peaks[0] <= limits.LINEAR_RANGE_V_PRIME
            and peaks[1] <= limits.LINEAR_RANGE_R_PRIME)


def _inside_at(run_peaks: Peaks, rudder_deg: float) -> bool:
    # Each rerun is a whole manoeuvre (about 15 per advice): the caller's deadline stops them.
    deadline.check()
    try:
        return inside_range(run_peaks(rudder_deg))
    except InvalidRequest:  # e.g. too small to reach the run's last event: not advisable
        return False


def largest_inside_rudder_deg(run_peaks: Peaks, rudder_deg: float) -> float | None:
    """Signed rudder angle, a multiple of 0.1 deg, whose run stays inside the range (None if
    no angle of at least 0.1 deg does). ``rudder_deg``'s own run is outside the range."""
    sign = math.copysign(1.0, rudder_deg)
    lo, hi = 0.0, abs(rudder_deg)
    while hi - lo > TOLERANCE_DEG:
        mid = 0.5 * (lo + hi)
        if _inside_at(run_peaks, sign * mid):
            lo = mid
        else:
            hi = mid
    advised = math.floor(lo / ADVICE_STEP_DEG + 1e-9) * ADVICE_STEP_DEG
    # The bracket's lower end is inside; rounding down is checked too (the peaks need not be
    # monotone in the angle everywhere).
    while advised >= ADVICE_STEP_DEG and not _inside_at(run_peaks, sign * advised):
        advised -= ADVICE_STEP_DEG
    if advised < ADVICE_STEP_DEG - 1e-12:
        return None
    return sign * round(advised, 1)
