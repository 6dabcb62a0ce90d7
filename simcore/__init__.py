"""ShipLab simulation core: the paper's linear sway-yaw model, solved exactly.

Public interface (see docs/science.md and the team contract):
``simulate(request) -> dict``, ``estimate(ship, speed_kn=None) -> dict``, ``InvalidRequest``,
``limits`` (ranges and defaults of every input), ``presets``, ``sweep(request, angles)`` and
``__version__``.
"""

from __future__ import annotations

__version__ = "1.0.0"

from . import limits, presets  # noqa: E402
from .errors import InvalidRequest  # noqa: E402
from .simulate import estimate, simulate  # noqa: E402
from .sweep import sweep  # noqa: E402

__all__ = [
    "InvalidRequest", "__version__", "estimate", "limits", "presets", "simulate", "sweep",
]
