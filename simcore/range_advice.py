"""The largest rudder angle whose run stays inside the linear range, found by rerunning it.

The response is not proportional to the rudder angle over a whole manoeuvre (an automatic run
lasts longer at a small angle, an unstable ship's growth does not scale), so the angle is solved
for: a safeguarded secant search on |rudder| with the same runner, output and thresholds as
the run itself.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from . import deadline, limits
from .errors import InvalidRequest

# The search stops when the bracket is this narrow (deg); the advice is rounded down to 0.1 deg.
TOLERANCE_DEG = 0.02
ADVICE_STEP_DEG = 0.1

Peaks = Callable[[float], tuple[float, float]]  # rudder angle (deg) -> (peak |v'|, peak |r'|)


def _ratio_at(run_peaks: Peaks, rudder_deg: float) -> float:
    """How far the run at this angle goes, in units of the range (<= 1 is inside)."""
    # Each rerun is a whole manoeuvre: the caller's deadline stops them.
    deadline.check()
    try:
        peak_v, peak_r = run_peaks(rudder_deg)
    except InvalidRequest:  # e.g. too small to reach the run's last event: not advisable
        return math.inf
    return max(peak_v / limits.LINEAR_RANGE_V_PRIME, peak_r / limits.LINEAR_RANGE_R_PRIME)


def largest_inside_rudder_deg(run_peaks: Peaks, rudder_deg: float,
                              ratio: float) -> float | None:
    """Signed rudder angle, a multiple of 0.1 deg, whose run stays inside the range (None if
    no angle of at least 0.1 deg does). ``ratio`` (> 1) is how far ``rudder_deg``'s own run
    leaves the range, max(|v'|/0.2, |r'|/0.3).

    Safeguarded secant from the origin: the next angle is a / ratio(a) (exact if the response
    were proportional), kept inside the bracket [inside, outside] and at least TOLERANCE_DEG
    from its ends, so the bracket closes to 2 TOLERANCE_DEG in a few reruns (about 5, against
    about 12 for plain bisection).
    """
    sign = math.copysign(1.0, rudder_deg)
    lo, hi = 0.0, abs(rudder_deg)
    a, g = hi, ratio
    for _ in range(60):
        if hi - lo <= 2.0 * TOLERANCE_DEG:  # so [lo + tol, hi - tol] below is never empty
            break
        guess = a / g if math.isfinite(g) and g > 0.0 else 0.5 * (lo + hi)
        if not lo < guess < hi:
            guess = 0.5 * (lo + hi)
        guess = min(max(guess, lo + TOLERANCE_DEG), hi - TOLERANCE_DEG)
        a, g = guess, _ratio_at(run_peaks, sign * guess)
        if g <= 1.0:
            lo = a
        else:
            hi = a
    advised = math.floor(lo / ADVICE_STEP_DEG + 1e-9) * ADVICE_STEP_DEG
    # The bracket's lower end is inside; rounding down is checked too (the peaks need not be
    # monotone in the angle everywhere).
    while advised >= ADVICE_STEP_DEG and _ratio_at(run_peaks, sign * advised) > 1.0:
        advised -= ADVICE_STEP_DEG
    if advised < ADVICE_STEP_DEG - 1e-12:
        return None
    return sign * round(advised, 1)
