"""The lab form's fields: labels and grouping here, ranges/defaults/units/help from simcore.limits.

Ranges live in one place (``simcore.limits``); this module only says how each input is shown.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from app.web.i18n import gettext as _

DERIVATIVE_NAMES = ("Yv", "Yr", "Nv", "Nr", "Yvdot", "Yrdot", "Nvdot", "Nrdot", "Ydelta", "Ndelta")

MANOEUVRE_KINDS = ("turning_circle", "zigzag", "pullout", "spiral")


@dataclass(frozen=True)
class FieldSpec:
    name: str  # dotted request path, also the HTML name, e.g. "ship.length_m"
    label: str
    kind: str = "number"  # number | select | list
    required: bool = True  # False: blank means "automatic" / "estimated"
    blank_means: str = ""
    only_for: tuple[str, ...] = ()  # manoeuvre kinds that use the field (empty: all)
    choices: tuple[tuple[str, str], ...] = ()
    limit: Any = None
    extra_help: str = ""

    @property
    def html_id(self) -> str:
        return "f-" + self.name.replace(".", "-")

    @property
    def unit(self) -> str:
        return str(getattr(self.limit, "unit", "") or "")

    @property
    def minimum(self) -> float | None:
        return getattr(self.limit, "min", None)

    @property
    def maximum(self) -> float | None:
        return getattr(self.limit, "max", None)

    @property
    def default(self) -> Any:
        return getattr(self.limit, "default", None)

    @property
    def help(self) -> str:
        parts = [str(getattr(self.limit, "help", "") or ""), self.extra_help]
        return " ".join(p for p in parts if p)


@dataclass
class FieldGroup:
    key: str
    legend: str
    fields: list[FieldSpec] = field(default_factory=list)


def _limit(name: str) -> Any:
    try:
        from simcore import limits
    except ImportError:  # pragma: no cover - simcore is a hard dependency; keeps pages importable
        return None
    fields = getattr(limits, "FIELDS", {})
    return fields.get(name)


def _spec(name: str, label: str, **kwargs: Any) -> FieldSpec:
    return FieldSpec(name=name, label=label, limit=_limit(name), **kwargs)


def kind_labels() -> dict[str, str]:
    return {
        "turning_circle": _("Turning circle"),
        "zigzag": _("Zig-zag"),
        "pullout": _("Pull-out"),
        "spiral": _("Spiral"),
    }


def model_choices() -> tuple[tuple[str, str], ...]:
    labels = {"linear": _("Linear sway–yaw (the paper's model)"), "mmg": _("MMG (nonlinear)")}
    limit = _limit("model")
    allowed = tuple(getattr(limit, "choices", None) or ("linear",))
    return tuple((name, labels.get(name, name)) for name in allowed)


def form_groups() -> list[FieldGroup]:
    """The groups of the lab form, in tab order."""
    kinds = kind_labels()
    ship = FieldGroup("ship", _("Ship particulars"), [
        _spec("ship.length_m", _("Waterline length L")),
        _spec("ship.beam_m", _("Beam B")),
        _spec("ship.draught_m", _("Draught T")),
        _spec("ship.block_coefficient", _("Block coefficient C_B")),
        _spec("ship.mass_t", _("Mass m")),
        _spec("ship.xcg_m", _("Centre of gravity from midship x_G")),
        _spec("ship.radius_of_gyration_ratio", _("Yaw radius of gyration k_zz/L")),
        _spec("ship.water_density_kg_m3", _("Water density ρ")),
        _spec("ship.rudder_area_m2", _("Rudder area A_R")),
        _spec("ship.rudder_lift_slope_per_deg", _("Rudder lift slope dC_L/dδ")),
    ])
    manoeuvre = FieldGroup("manoeuvre", _("Manoeuvre"), [
        _spec("manoeuvre.kind", _("Manoeuvre"), kind="select",
              choices=tuple((k, kinds[k]) for k in MANOEUVRE_KINDS)),
        _spec("manoeuvre.speed_kn", _("Approach speed")),
        _spec("manoeuvre.rudder_deg", _("Rudder angle δ"), only_for=("turning_circle", "zigzag", "pullout"),
              extra_help=_("Positive rudder turns the ship to port.")),
        _spec("manoeuvre.heading_deg", _("Heading change to reverse the rudder"), only_for=("zigzag",)),
        _spec("manoeuvre.rudder_angles_deg", _("Rudder angles of the spiral"), kind="list",
              only_for=("spiral",), extra_help=_("Comma-separated list, e.g. 20, 10, 5, 0, -5, -10, -20.")),
        _spec("manoeuvre.rudder_rate_deg_s", _("Rudder rate"), required=False,
              blank_means=_("Leave blank for a step rudder.")),
        _spec("manoeuvre.duration_s", _("Duration"), required=False,
              blank_means=_("Leave blank to run until the manoeuvre is complete.")),
        _spec("model", _("Model"), kind="select", choices=model_choices()),
    ])
    advanced = FieldGroup("derivatives", _("Hydrodynamic derivatives (prime system)"), [
        _spec(f"ship.derivatives.{name}", name, required=False,
              blank_means=_("Leave blank to use the estimate."))
        for name in DERIVATIVE_NAMES
    ])
    return [ship, manoeuvre, advanced]


def all_fields() -> dict[str, FieldSpec]:
    return {spec.name: spec for group in form_groups() for spec in group.fields}
