"""``shiplab admin login-link|revoke``: the administrator's browser session (see
``app.lti.registration_cli``, which holds both link commands)."""

from __future__ import annotations

from app.lti.registration_cli import add_admin_arguments as add_arguments
from app.lti.registration_cli import run_admin as run

__all__ = ["add_arguments", "run"]
