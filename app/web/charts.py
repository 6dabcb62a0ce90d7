"""Simulation result -> the JSON the page's chart script draws, and the tables behind the charts.

Geometry that a student should be able to check (where the 90/180/360° points are, which segment
the advance is) is computed here, in Python, from the same series the API returns; the browser only
draws it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from app.web.i18n import gettext as _

SERIES_ORDER = ("t_s", "x_m", "y_m", "psi_deg", "r_deg_s", "v_m_s", "rudder_deg")
HEADING_EVENTS_DEG = (90.0, 180.0, 360.0)
OUTLINE_COUNT = 6


def series_keys(series: Mapping[str, Sequence[float]]) -> list[str]:
    """Series names in the contract's order, then any extras the core adds."""
    keys = [k for k in SERIES_ORDER if series.get(k)]
    keys += sorted(k for k in series if k not in SERIES_ORDER and series.get(k))
    return keys  # empty columns (a spiral has no time axis) are left out


def _interpolate(
    series: Mapping[str, Sequence[float]], i: int, fraction: float
) -> dict[str, float]:
    out: dict[str, float] = {}
    for key in ("t_s", "x_m", "y_m", "psi_deg"):
        values = series.get(key)
        if values is None:
            continue
        a, b = values[i - 1], values[i]
        out[key] = a + (b - a) * fraction
    return out


def heading_crossing(
    series: Mapping[str, Sequence[float]], change_deg: float
) -> dict[str, float] | None:
    """The state (interpolated linearly) where |ψ − ψ0| first reaches ``change_deg``."""
    psi = series.get("psi_deg") or []
    if len(psi) < 2:
        return None
    psi0 = psi[0]
    for i in range(1, len(psi)):
        before, after = abs(psi[i - 1] - psi0), abs(psi[i] - psi0)
        if after >= change_deg > before:
            fraction = (change_deg - before) / (after - before)
            return _interpolate(series, i, fraction)
    return None


def drift_deg(v_m_s: Sequence[float], speed_m_s: float) -> list[float]:
    """Drift angle β = atan2(-v, U) in degrees, positive while the ship slides to port: the
    convention of simcore's steady_drift_angle_deg (docs/science.md section 1), so the chart and
    the table agree in sign."""
    if speed_m_s <= 0:
        return [0.0 for _v in v_m_s]
    return [math.degrees(math.atan2(-v, speed_m_s)) for v in v_m_s]


def _extrema(t: Sequence[float], psi: Sequence[float]) -> list[tuple[float, float]]:
    """Local extrema of the heading (where the yaw rate changes sign), in time order."""
    found: list[tuple[float, float]] = []
    for i in range(1, len(psi) - 1):
        left, right = psi[i] - psi[i - 1], psi[i + 1] - psi[i]
        if left * right < 0 or (left != 0 and right == 0):
            found.append((t[i], psi[i]))
    return found


def chart_labels() -> dict[str, str]:
    return {
        "track": _("Track of midship point"),
        "fixed_step": _("Fixed-step 5 s answer"),
        "events": _("Heading change points"),
        "overshoots": _("Overshoots"),
        "x_axis": _("x, along the original course (m)"),
        "y_axis": _("y, to starboard (m)"),
        "t_s": _("Time (s)"),
        "deg": _("Angle (°)"),
        "deg_s": _("Yaw rate (°/s)"),
        "m_s": _("Sway velocity (m/s)"),
        "drift_axis": _("Drift angle (°)"),
        "psi_deg": _("Heading ψ"),
        "r_deg_s": _("Yaw rate r"),
        "v_m_s": _("Sway velocity v"),
        "drift_deg": _("Drift angle β"),
        "rudder_deg": _("Rudder angle δ"),
        "spiral_x": _("Rudder angle δ (°)"),
        "spiral_y": _("Steady yaw rate r (°/s)"),
        "spiral_trace": _("Steady yaw rate"),
    }


def column_labels() -> dict[str, str]:
    """Headers of the data tables and the CSV's meaning (symbol and unit)."""
    return {
        "t_s": _("t (s)"), "x_m": _("x (m)"), "y_m": _("y (m)"), "psi_deg": _("ψ (°)"),
        "r_deg_s": _("r (°/s)"), "v_m_s": _("v (m/s)"), "drift_deg": _("β (°)"),
        "rudder_deg": _("δ (°)"), "radius_m": _("R (m)"),
    }


def _fmt(value: float) -> str:
    return f"{value:.1f}"


def build_chart_data(
    run: Mapping[str, Any], fixed_step: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """Everything the results page draws, from a run as ``get_simulation`` returns it."""
    request = run.get("request") or {}
    manoeuvre = request.get("manoeuvre") or {}
    kind = manoeuvre.get("kind", "turning_circle")
    model = run.get("model") or {}
    metrics = run.get("metrics") or {}
    series = dict(run.get("series") or {})
    length_m = float(model.get("length_m") or (request.get("ship") or {}).get("length_m") or 0.0)
    beam_m = float((request.get("ship") or {}).get("beam_m") or run.get("beam_m") or length_m / 6.5)
    speed_m_s = float(model.get("speed_m_s") or 0.0)
    if "v_m_s" in series:
        series["drift_deg"] = drift_deg(series["v_m_s"], speed_m_s)

    data: dict[str, Any] = {
        "kind": kind,
        "length_m": length_m,
        "beam_m": beam_m,
        "speed_m_s": speed_m_s,
        "series": series,
        "events": [],
        "dimensions": [],
        "outlines": [],
        "overshoots": [],
        "labels": chart_labels(),
    }
    if fixed_step is not None:
        fs = fixed_step.get("series") or {}
        data["fixed_step"] = {"x_m": fs.get("x_m", []), "y_m": fs.get("y_m", [])}

    crossings = {angle: heading_crossing(series, angle) for angle in HEADING_EVENTS_DEG}
    for angle, point in crossings.items():
        # Heading-change points mean something for a turn from a straight course only.
        if point is not None and kind == "turning_circle":
            data["events"].append({"label": f"{angle:.0f}°", **point})

    turn_sign = 1.0
    if crossings[90.0] is not None and crossings[90.0]["y_m"] < 0:
        turn_sign = -1.0
    if kind == "turning_circle":
        p90, p180 = crossings[90.0], crossings[180.0]
        if p90 is not None:
            advance = float(metrics.get("advance_m", abs(p90["x_m"])))
            transfer = float(metrics.get("transfer_m", abs(p90["y_m"])))
            offset = -turn_sign * max(0.12 * abs(p90["y_m"]), 0.5 * length_m)
            data["dimensions"].append({
                "name": "advance", "label": _("Advance") + f" {_fmt(advance)} m",
                "from": [0.0, offset], "to": [p90["x_m"], offset],
            })
            data["dimensions"].append({
                "name": "transfer", "label": _("Transfer") + f" {_fmt(transfer)} m",
                "from": [p90["x_m"], 0.0], "to": [p90["x_m"], p90["y_m"]],
            })
        if p180 is not None:
            diameter = float(metrics.get("tactical_diameter_m", abs(p180["y_m"])))
            data["dimensions"].append({
                "name": "tactical_diameter",
                "label": _("Tactical diameter") + f" {_fmt(diameter)} m",
                "from": [p180["x_m"], 0.0], "to": [p180["x_m"], p180["y_m"]],
            })

    t = series.get("t_s") or []
    if t and "x_m" in series and "y_m" in series and "psi_deg" in series and length_m > 0:
        end = len(t) - 1
        p360 = crossings[360.0]
        if kind == "turning_circle" and p360 is not None:
            end = min(end, next((i for i, ti in enumerate(t) if ti >= p360["t_s"]), end))
        for k in range(OUTLINE_COUNT + 1):
            i = round(k * end / OUTLINE_COUNT)
            data["outlines"].append({
                "t_s": t[i], "x_m": series["x_m"][i], "y_m": series["y_m"][i],
                "psi_deg": series["psi_deg"][i],
            })

    if kind == "zigzag" and t and "psi_deg" in series:
        data["zigzag_heading_deg"] = manoeuvre.get("heading_deg")
        peaks = _extrema(t, series["psi_deg"])[:2]
        names = (
            (_("1st overshoot"), metrics.get("first_overshoot_deg")),
            (_("2nd overshoot"), metrics.get("second_overshoot_deg")),
        )
        for (t_peak, psi_peak), (name, value) in zip(peaks, names, strict=False):
            label = name if value is None else f"{name} {float(value):.1f}°"
            data["overshoots"].append({"t_s": t_peak, "psi_deg": psi_peak, "label": label})
    return data


def sample_rows(series: Mapping[str, Sequence[float]], max_rows: int) -> list[dict[str, float]]:
    """At most ``max_rows`` evenly spaced rows of the series (first and last always kept)."""
    keys = series_keys(series)
    n = min((len(series[k]) for k in keys), default=0)
    if n == 0:
        return []
    if n <= max_rows:
        indices = list(range(n))
    else:
        indices = sorted({round(j * (n - 1) / (max_rows - 1)) for j in range(max_rows)})
    return [{k: series[k][i] for k in keys} for i in indices]
