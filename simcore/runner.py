"""Shared last step of every time-domain manoeuvre: series, x/y at events, transverse extremes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .linear import FloatArray, Piecewise
from .request import OutputOptions
from .series import sample_times
from .trajectory import TrackIntegral, integrate_track, transverse_extremes

RAD = math.pi / 180.0


@dataclass
class RunResult:
    metrics: dict[str, float | None]
    columns: dict[str, FloatArray]
    peak_v_prime: float
    peak_r_prime: float
    warnings: list[str] = field(default_factory=list)
    events: dict[str, float] = field(default_factory=dict)


@dataclass
class Finished:
    columns: dict[str, FloatArray]
    peak_v_prime: float
    peak_r_prime: float
    positions: dict[str, tuple[float, float]]  # event name -> (x, y)
    y_max: float
    y_min: float
    track: TrackIntegral


def finish(pw: Piecewise, t_end: float, events: dict[str, float],
           output: OutputOptions) -> Finished:
    """Sample the series on [0, t_end] and integrate x, y exactly at samples and events."""
    t_series = sample_times(t_end, output)
    v_s, r_s, psi_s, delta_s = pw.evaluate(t_series)
    sy = pw.system
    peak_v = float(np.max(np.abs(v_s)))
    peak_r = float(np.max(np.abs(r_s)))
    rate_scale = max(sy.rate_scale, peak_r * sy.k)
    inside = [t for t in (*pw.starts[1:], *events.values()) if 0.0 < t < t_end]
    boundaries = np.unique(np.concatenate((t_series, np.asarray(inside, dtype=np.float64))))
    track = integrate_track(pw, boundaries, rate_scale)
    idx = np.searchsorted(boundaries, t_series)
    x_s, y_s = track.x_m[idx], track.y_m[idx]
    positions: dict[str, tuple[float, float]] = {}
    for name, t in events.items():
        if 0.0 <= t <= t_end:
            j = int(np.searchsorted(boundaries, t))
            positions[name] = (float(track.x_m[j]), float(track.y_m[j]))
    y_max, y_min = transverse_extremes(pw, track, t_end, float(y_s[-1]))
    columns = {
        "t_s": t_series, "x_m": x_s, "y_m": y_s, "psi_deg": psi_s / RAD,
        "r_deg_s": r_s * (sy.k / RAD), "v_m_s": v_s * sy.speed_m_s,
        "rudder_deg": delta_s / RAD,
    }
    return Finished(columns, peak_v, peak_r, positions, y_max, y_min, track)
