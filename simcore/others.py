"""Initial turning, pull-out and spiral."""

from __future__ import annotations

import math

import numpy as np

from . import limits
from .errors import InvalidRequest, field_error
from .linear import LinearSystem, Piecewise
from .request import Manoeuvre, OutputOptions
from .runner import RAD, RunResult, finish
from .schedule import heading_crossing, march_steps, move_rudder, start_rudder, turn_sign
from .trajectory import choose_rule, gauss_rule
from .turning import cap_error, hold_rudder


def path_length(pw: Piecewise, t_end: float, rate_scale: float) -> float:
    """Distance travelled along the track, integral of U sqrt(1 + v'^2) dt (Gauss-Legendre)."""
    panels = max(1, math.ceil(rate_scale * t_end / 1.5))
    n, m = choose_rule(rate_scale * t_end / panels)
    panels *= m
    xi, w = gauss_rule(n)
    edges = np.linspace(0.0, t_end, panels + 1)
    half = 0.5 * np.diff(edges)
    nodes = (0.5 * (edges[1:] + edges[:-1]))[:, None] + half[:, None] * xi
    v = pw.evaluate(nodes)[0]
    speed = pw.system.speed_m_s * np.sqrt(1.0 + v * v)
    return float(np.sum((speed * w).sum(axis=1) * half))


def initial_turning(system: LinearSystem, man: Manoeuvre, output: OutputOptions) -> RunResult:
    """Rudder ``rudder_deg`` from a straight course until the heading changed ``heading_deg``."""
    delta, pw, sign, h0, h_max, t_limit = hold_rudder(system, man)
    t_hit = heading_crossing(pw, sign, man.heading_deg * RAD, 0.0, t_limit, h0, h_max)
    if t_hit is None and man.duration_s is None:
        raise cap_error("heading_deg", f"a {man.heading_deg:g} deg heading change",
                        abs(pw.state(t_limit)[2]) / RAD)
    t_end = man.duration_s if man.duration_s is not None else t_hit
    assert t_end is not None
    events = {"heading": t_hit} if t_hit is not None else {}
    done = finish(pw, t_end, events, output)
    pos = done.positions.get("heading")
    metrics: dict[str, float | None] = {
        "time_to_heading_s": t_hit,
        "advance_at_heading_m": abs(pos[0]) if pos else None,
        "transfer_at_heading_m": abs(pos[1]) if pos else None,
        "distance_travelled_m": (path_length(pw, t_hit, system.rate_scale)
                                 if t_hit is not None else None),
    }
    if metrics["distance_travelled_m"] is not None:
        metrics["distance_travelled_over_length"] = (
            metrics["distance_travelled_m"] / system.length_m)
    metrics["duration_s"] = t_end
    warnings = [] if t_hit is not None else [
        f"The heading did not change {man.heading_deg:g} deg within duration_s; leave it "
        "empty (automatic) or make it longer."]
    return RunResult(metrics, done.columns, done.peak_v_prime, done.peak_r_prime, warnings,
                     events)


def pullout(system: LinearSystem, man: Manoeuvre, output: OutputOptions) -> RunResult:
    """Rudder back to midship from a turn with ``rudder_deg``; follow the yaw rate.

    A stable ship (C > 0) starts in its exact steady turn; an unstable one has none, so it
    starts where a turning circle from a straight course reaches 360 deg. At t = 0 the rudder
    moves to 0 (step or at ``rudder_rate_deg_s``). Default duration: 5 / |slowest eigenvalue|
    (the yaw rate of a stable ship has then fallen below 1 % of its start), capped.
    """
    delta = man.rudder_deg * RAD
    rate = None if man.rudder_rate_deg_s is None else man.rudder_rate_deg_s * RAD
    sign = turn_sign(system, delta)
    if system.stable:
        v0, r0 = system.steady(delta)
    else:
        approach, _ = start_rudder(system, delta, None)
        h0, h_max = march_steps(system, delta)
        t360 = heading_crossing(approach, sign, 2 * math.pi, 0.0, limits.DURATION_CAP_S, h0,
                                h_max)
        if t360 is None:
            raise cap_error("rudder_deg", "the approach turn", 0.0)
        v0, r0 = approach.state(t360)[:2]
    pw = Piecewise(system)
    pw.add_piece(0.0, v0, r0, 0.0, delta, 0.0)
    move_rudder(pw, 0.0, delta, 0.0, rate)
    slow = min(abs(system.lam1), abs(system.lam2)) if system.kind == "real" else abs(system.mu)
    t_end = man.duration_s if man.duration_s is not None else min(
        5.0 / max(slow, 1e-12), limits.DURATION_CAP_S)
    if not math.isfinite(t_end) or t_end <= 0.0:
        raise InvalidRequest([field_error(["manoeuvre", "duration_s"],
                                          "set duration_s for this ship", "duration_needed")])
    done = finish(pw, t_end, {}, output)
    r_start = r0 * system.k / RAD
    r_end = float(done.columns["r_deg_s"][-1])
    metrics: dict[str, float | None] = {
        "initial_yaw_rate_deg_s": r_start,
        "final_yaw_rate_deg_s": r_end,
        "yaw_rate_ratio": r_end / r_start if r_start else None,
        "heading_change_deg": float(done.columns["psi_deg"][-1]),
        "duration_s": t_end,
    }
    warnings = []
    if not system.stable:
        warnings.append(
            "Pull-out of an unstable ship: with the rudder amidships the yaw rate does not die "
            "out (in the linear model it grows), which is what directional instability means.")
    return RunResult(metrics, done.columns, done.peak_v_prime, max(done.peak_r_prime, abs(r0)),
                     warnings, {})


def spiral(system: LinearSystem, man: Manoeuvre) -> RunResult:
    """Steady yaw rate against rudder angle (closed form; the linear model gives a line)."""
    angles = np.asarray(man.rudder_angles_deg, dtype=np.float64)
    warnings: list[str] = []
    if system.stable:
        v_u, r_u = system.steady(1.0)
        v = v_u * angles * RAD
        r = r_u * angles * RAD
        r_deg_s = r * system.k / RAD
        with np.errstate(divide="ignore"):
            radius = system.length_m * np.sqrt(1.0 + v * v) / np.abs(r)
        gain: float | None = r_u * system.k  # (rad/s)/rad = (deg/s)/deg
        peak_v = float(np.max(np.abs(v)))
        peak_r = float(np.max(np.abs(r)))
    else:
        nan = np.full(angles.shape, np.nan)
        v, r_deg_s, radius, gain = nan, nan, nan, None
        peak_v = peak_r = 0.0
        warnings.append(
            "The ship is directionally unstable (C <= 0 or tr(A) >= 0): its linear steady turns "
            "are unstable, never reached by holding a rudder angle, so the spiral test (which "
            "holds each angle until the turn settles) has no points and no gain; a reverse "
            "spiral would reach them, and a real unstable ship shows a hysteresis loop around "
            "midship.")
    cols = {"rudder_deg": angles, "r_deg_s": r_deg_s, "v_m_s": v * system.speed_m_s,
            "radius_m": radius}
    metrics: dict[str, float | None] = {"yaw_rate_gain_deg_s_per_deg": gain,
                                        "points": float(angles.size)}
    return RunResult(metrics, cols, peak_v, peak_r, warnings, {})
