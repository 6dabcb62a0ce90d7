"""Jinja rendering for the LTI pages (``templates/lti/``), autoescaped."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fastapi.responses import HTMLResponse
from jinja2 import Environment, FileSystemLoader, select_autoescape

TEMPLATES_DIR = Path(__file__).resolve().parents[2] / "templates"

_env = Environment(loader=FileSystemLoader(str(TEMPLATES_DIR)),
                   autoescape=select_autoescape(["html", "xml"]), trim_blocks=True,
                   lstrip_blocks=True)


def render(name: str, status_code: int = 200, **context: Any) -> HTMLResponse:
    response = HTMLResponse(_env.get_template(f"lti/{name}").render(**context),
                            status_code=status_code)
    # Tokens travel in URLs inside the tool: never leak them to other sites.
    response.headers["Referrer-Policy"] = "same-origin"
    response.headers["Cache-Control"] = "no-store"
    return response


def refused(message: str, status_code: int, new_window_url: str | None = None) -> HTMLResponse:
    return render("message.html", status_code, title="Launch refused", message=message,
                  new_window_url=new_window_url)
