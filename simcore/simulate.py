"""``simulate(request) -> dict``: the one entry point (contract.md, model "linear")."""

from __future__ import annotations

import math
from typing import Any

from . import __version__
from .advice import linear_range_warning, stability_warnings
from .criteria import turning_criteria
from .derivatives import LinearModel, build_model
from .errors import InvalidRequest, field_error
from .indices import model_block
from .linear import LinearSystem, SingularSystem, build_system
from .request import ShipParticulars, parse_request, parse_ship
from .series import empty_series, to_lists
from .turning import RunResult, turning_circle


def _system(model: LinearModel, speed_m_s: float, length_m: float) -> LinearSystem:
    try:
        return build_system(model, speed_m_s, length_m)
    except SingularSystem as exc:
        raise InvalidRequest([field_error(
            ["ship", "derivatives"],
            "these derivatives give C = 0 (neutral stability) or a singular mass matrix, for "
            "which the linear model has no unique solution; change one derivative slightly",
            "singular_model")]) from exc


def simulate(request: dict[str, Any]) -> dict[str, Any]:
    """Run one manoeuvre. Raises ``InvalidRequest`` (with field paths) for any bad input."""
    req = parse_request(request)
    ship, man = req.ship, req.manoeuvre
    model = build_model(ship)
    speed = man.speed_m_s
    system = _system(model, speed, ship.length_m)
    block = _model_block(model, ship, speed)
    warnings = stability_warnings(model, block.get("nomoto", {}).get("T1_s"),
                                  block.get("length_over_speed_s"))
    if man.kind == "turning_circle":
        run: RunResult = turning_circle(system, man, req.output)
        criteria = turning_criteria(run.metrics, ship.length_m, man.rudder_deg)
    else:
        raise InvalidRequest([field_error(["manoeuvre", "kind"],
                                          f"{man.kind} is not available yet", "not_available")])
    warnings.extend(run.warnings)
    warnings.extend(linear_range_warning(run.peak_v_prime, run.peak_r_prime, man.rudder_deg))
    series = to_lists(run.columns) if req.output.include_series else empty_series()
    return {
        "metrics": _finite(run.metrics),
        "criteria": criteria,
        "warnings": warnings,
        "model": block,
        "series": series,
        "version": __version__,
    }


def _model_block(model: LinearModel, ship: ShipParticulars, speed: float | None) -> dict[str, Any]:
    return model_block(model, ship.length_m, speed, ship.water_density_kg_m3)


def estimate(ship: dict[str, Any], speed_kn: float | None = None) -> dict[str, Any]:
    """The ``model`` block (derivatives, mass properties, C, Nomoto indices) without a run."""
    particulars = parse_ship(ship)
    model = build_model(particulars)
    speed = None
    if speed_kn is not None:
        if (isinstance(speed_kn, bool) or not isinstance(speed_kn, (int, float))
                or not math.isfinite(speed_kn) or speed_kn <= 0):
            raise InvalidRequest([field_error(["speed_kn"], "speed_kn must be a number > 0",
                                              "too_small")])
        speed = float(speed_kn) * 1852.0 / 3600.0
    _system(model, speed or 1.0, particulars.length_m)
    return _model_block(model, particulars, speed)


def _finite(metrics: dict[str, float | None]) -> dict[str, float | None]:
    """JSON has no inf/NaN: report a diverged value as null."""
    return {k: (v if v is None or math.isfinite(v) else None) for k, v in metrics.items()}
