"""Shared last step of every time-domain manoeuvre: series, x/y at events, transverse extremes."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .linear import FloatArray, Piecewise
from .request import OutputOptions
from .series import sample_times
from .trajectory import TrackIntegral, integrate_track, y_at_scalar, y_rate_roots

IntArray = NDArray[np.intp]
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


def merge_times(grid: FloatArray, extra: list[float]) -> tuple[FloatArray, IntArray]:
    """Sorted union of a sorted grid and a few sorted extra times, and where the grid went."""
    pos = np.searchsorted(grid, extra)
    keep = [i for i, (p, t) in enumerate(zip(pos.tolist(), extra, strict=True))
            if not (p < grid.size and grid[p] == t)]
    if not keep:
        return grid, np.arange(grid.size)
    merged: FloatArray = np.insert(grid, pos[keep], np.asarray(extra)[keep])
    idx: IntArray = np.arange(grid.size) + np.searchsorted(pos[keep], np.arange(grid.size),
                                                           side="right")
    return merged, idx


def finish(pw: Piecewise, t_end: float, events: dict[str, float],
           output: OutputOptions) -> Finished:
    """Sample the series on [0, t_end] and integrate x, y exactly at samples and events."""
    t_series = sample_times(t_end, output)
    inside = sorted({t for t in pw.starts[1:] if 0.0 < t < t_end})
    if inside:  # rudder breakpoints become panel ends too, so no panel straddles a kink
        boundaries, idx = merge_times(t_series, inside)
    else:
        boundaries, idx = t_series, None
    sy = pw.system
    names = [name for name, t in events.items() if 0.0 <= t <= t_end]
    # The quadrature order depends on the fastest rate: the eigenvalues and the peak yaw rate,
    # the latter taken from the closed form at the events, breakpoints and ends.
    probe = [0.0, t_end, *inside, *(events[nm] for nm in names)]
    peak_r = max(abs(pw.state(t)[1]) for t in probe)
    track = integrate_track(pw, boundaries, max(sy.rate_scale, 1.5 * peak_r * sy.k),
                            [events[nm] for nm in names])
    v_b, r_b, psi_b, delta_b = track.values
    roots = y_rate_roots(pw, track)
    positions = {nm: (p.real, p.imag) for nm, p in zip(names, track.extra_xy, strict=True)}
    y_end = float(track.y_m[-1])
    y_candidates = [0.0, y_end, *(y_at_scalar(pw, track, t) for t in roots)]
    peak_v = float(abs(v_b).max())
    peak_r = max(peak_r, float(abs(r_b).max()))
    if idx is not None:
        v_b, r_b, psi_b, delta_b = v_b[idx], r_b[idx], psi_b[idx], delta_b[idx]
        x_s, y_s = track.x_m[idx], track.y_m[idx]
    else:
        x_s, y_s = track.x_m, track.y_m
    columns = {
        "t_s": t_series, "x_m": x_s, "y_m": y_s, "psi_deg": psi_b * (1.0 / RAD),
        "r_deg_s": r_b * (sy.k / RAD), "v_m_s": v_b * sy.speed_m_s,
        "rudder_deg": delta_b * (1.0 / RAD),
    }
    return Finished(columns, peak_v, peak_r, positions, max(y_candidates), min(y_candidates),
                    track)
