"""Launch tokens in URLs never reach the access log (a real uvicorn server logging at info)."""

from __future__ import annotations

import sys
from pathlib import Path

import httpx

from app.core.log_redaction import REDACTED, redact_url
from tests.support.server import LiveServer


def test_only_the_secret_parameters_are_rewritten() -> None:
    assert redact_url("/lti/assignment?lt=abc.def-1&x=2") == f"/lti/assignment?lt={REDACTED}&x=2"
    assert redact_url("/runs?x=1&lt=abc#top") == f"/runs?x=1&lt={REDACTED}#top"
    assert redact_url("/runs?alt=keep&salt=keep") == "/runs?alt=keep&salt=keep"
    assert redact_url("/runs/lt=not-a-query") == "/runs/lt=not-a-query"


class InfoLogServer(LiveServer):
    def command(self) -> list[str]:
        return [sys.executable, "-m", "uvicorn", "--factory", "app.main:create_app",
                "--host", "127.0.0.1", "--port", str(self.port), "--log-level", "info"]


def test_access_log_shows_the_request_but_not_the_token(tmp_path: Path) -> None:
    server = InfoLogServer(data_dir=tmp_path / "var").start()
    secret = "eyJvd25lcl9pZCI6MX0.Zq9-secret-signature"
    try:
        assert httpx.get(f"{server.url}/healthz?probe=1&lt={secret}").status_code == 200
        httpx.get(f"{server.url}/lti/assignment?lt={secret}")
    finally:
        server.stop()
    log = server.log()
    assert "/healthz?probe=1&lt=[redacted]" in log and "/lti/assignment?lt=[redacted]" in log
    assert secret not in log
