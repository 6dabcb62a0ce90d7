"""Turning circle: rudder to ``rudder_deg`` (step or ramp), run past a 360 deg heading change."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import limits
from .errors import InvalidRequest, field_error
from .linear import FloatArray, LinearSystem, Piecewise
from .request import Manoeuvre, OutputOptions
from .schedule import heading_crossing, march_steps, start_rudder, turn_sign
from .series import sample_times
from .trajectory import integrate_track, transverse_extremes

RAD = math.pi / 180.0


@dataclass
class RunResult:
    metrics: dict[str, float | None]
    columns: dict[str, FloatArray]
    peak_v_prime: float
    peak_r_prime: float
    warnings: list[str] = field(default_factory=list)
    events: dict[str, float] = field(default_factory=dict)


def series_columns(pw: Piecewise, t: FloatArray, x: FloatArray,
                   y: FloatArray) -> tuple[dict[str, FloatArray], float, float]:
    """The contract's series columns at times t, and the peak |v'|, |r'| over them."""
    v, r, psi, delta = pw.evaluate(t)
    sy = pw.system
    cols = {
        "t_s": t, "x_m": x, "y_m": y, "psi_deg": psi / RAD, "r_deg_s": r * (sy.k / RAD),
        "v_m_s": v * sy.speed_m_s, "rudder_deg": delta / RAD,
    }
    return cols, float(np.max(np.abs(v))), float(np.max(np.abs(r)))


def steady_turn(system: LinearSystem, delta_rad: float) -> dict[str, float | None]:
    """Closed-form steady turn: radius L sqrt(1 + v'^2) / |r'|, yaw rate and drift angle."""
    if system.det <= 0.0:
        return {"steady_turning_radius_m": None, "steady_yaw_rate_deg_s": None,
                "steady_drift_angle_deg": None}
    v_ss, r_ss = system.steady(delta_rad)
    radius = system.length_m * math.sqrt(1.0 + v_ss * v_ss) / abs(r_ss) if r_ss else None
    return {
        "steady_turning_radius_m": radius,
        "steady_yaw_rate_deg_s": r_ss * system.k / RAD,
        # Drift angle beta = atan(-v/u) (positive when the bow points inside the turn to stbd).
        "steady_drift_angle_deg": math.atan2(-v_ss, 1.0) / RAD,
    }


def turning_circle(system: LinearSystem, man: Manoeuvre, output: OutputOptions) -> RunResult:
    delta = man.rudder_deg * RAD
    rate = None if man.rudder_rate_deg_s is None else man.rudder_rate_deg_s * RAD
    pw, t_ramp = start_rudder(system, delta, rate)
    sign = turn_sign(system, delta)
    h0, h_max = march_steps(system, delta)
    t_limit = man.duration_s if man.duration_s is not None else limits.DURATION_CAP_S
    events: dict[str, float] = {}
    t_prev = 0.0
    for deg in (90, 180, 360):
        t_hit = heading_crossing(pw, sign, deg * RAD, t_prev, t_limit, h0, h_max)
        if t_hit is None:
            break
        events[f"t{deg}"] = t_hit
        t_prev = t_hit
    if man.duration_s is None:
        if "t360" not in events:
            reached = abs(pw.state(t_limit)[2]) / RAD
            raise InvalidRequest([field_error(
                ["manoeuvre", "rudder_deg"],
                f"the heading changes only {reached:.0f} deg within the cap of "
                f"{limits.DURATION_CAP_S:.0f} s, so no 360 deg turn can be measured; use a "
                "larger rudder angle or set manoeuvre.duration_s", "duration_cap")])
        t_end = events["t360"] * (1.0 + limits.TURNING_MARGIN_FRACTION)
    else:
        t_end = man.duration_s

    t_series = sample_times(t_end, output)
    v_s, r_s, _, _ = pw.evaluate(t_series)
    rate_scale = max(system.rate_scale, float(np.max(np.abs(r_s))) * system.k)
    extra = [t for t in (t_ramp, *events.values()) if 0.0 < t < t_end]
    boundaries = np.unique(np.concatenate((t_series, np.asarray(extra))))
    track = integrate_track(pw, boundaries, rate_scale)
    idx = np.searchsorted(boundaries, t_series)
    x_s, y_s = track.x_m[idx], track.y_m[idx]
    columns, peak_v, peak_r = series_columns(pw, t_series, x_s, y_s)
    y_max, y_min = transverse_extremes(pw, track, t_end, float(y_s[-1]))

    def at(name: str) -> tuple[float, float] | None:
        if name not in events:
            return None
        j = int(np.searchsorted(boundaries, events[name]))
        return float(track.x_m[j]), float(track.y_m[j])

    p90, p180 = at("t90"), at("t180")
    length = system.length_m
    metrics: dict[str, float | None] = {
        "advance_m": abs(p90[0]) if p90 else None,
        "transfer_m": abs(p90[1]) if p90 else None,
        "tactical_diameter_m": abs(p180[1]) if p180 else None,
        "tactical_diameter_over_length": abs(p180[1]) / length if p180 else None,
    }
    steady = steady_turn(system, delta)
    metrics["steady_turning_radius_m"] = steady.pop("steady_turning_radius_m")
    metrics["max_transverse_m"] = y_max
    metrics["min_transverse_m"] = y_min
    for deg in (90, 180, 360):
        metrics[f"time_to_{deg}_deg_s"] = events.get(f"t{deg}")
    metrics.update(steady)
    metrics["duration_s"] = t_end
    warnings: list[str] = []
    missing = [f"{d} deg" for d in (90, 180, 360) if f"t{d}" not in events]
    if missing:
        warnings.append(
            f"The heading did not reach {', '.join(missing)} within duration_s = {t_end:g} s, "
            "so the metrics that need it are null; leave duration_s empty (automatic) or "
            "make it longer.")
    return RunResult(metrics, columns, max(peak_v, abs(float(v_s[-1]))),
                     max(peak_r, abs(float(r_s[-1]))), warnings, events)
