"""A tiny LMS (or attacker posing as one) for Dynamic Registration tests: an ``http.server``
thread on loopback that answers the OpenID configuration and registration requests it is told
to, and records every request the tool makes to it. Plus the CLI steps an administrator takes.
"""

from __future__ import annotations

import contextlib
import json
import threading
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any
from urllib.parse import urlencode

from tests.app.lti.flow import shiplab_in_process
from tests.support.lti_platform import TOOL_CONF, free_port
from tests.support.server import LiveServer

CONF_PATH = "/.well-known/openid-configuration"
Answer = tuple[int, dict[str, str], bytes]


@dataclass
class FakePlatform:
    """A loopback HTTP server answering like an LMS (or an attacker posing as one)."""

    host: str = "127.0.0.1"
    port: int = 0
    issuer: str = ""
    conf_overrides: dict[str, Any] = field(default_factory=dict)
    routes: dict[tuple[str, str], Callable[[bytes], Answer]] = field(default_factory=dict)
    requests: list[tuple[str, str]] = field(default_factory=list)
    client_id: str = field(default_factory=lambda: "fake-" + uuid.uuid4().hex[:8])
    deployment_id: str = "fake-deployment"

    def __post_init__(self) -> None:
        self.port = self.port or free_port(self.host)
        self.issuer = self.issuer or self.url
        self.routes.setdefault(("GET", CONF_PATH), lambda _: self.json(self.configuration()))
        self.routes.setdefault(("POST", "/register"), lambda body: self.json({
            **json.loads(body), "client_id": self.client_id,
            TOOL_CONF: {"deployment_id": self.deployment_id}}))

    @property
    def url(self) -> str:
        return f"http://{self.host}:{self.port}"

    @property
    def netloc(self) -> str:
        return f"{self.host}:{self.port}"

    def configuration(self) -> dict[str, Any]:
        return {"issuer": self.issuer, "authorization_endpoint": f"{self.url}/auth",
                "token_endpoint": f"{self.url}/token", "jwks_uri": f"{self.url}/jwks",
                "registration_endpoint": f"{self.url}/register", **self.conf_overrides}

    @staticmethod
    def json(data: Any, status: int = 200) -> Answer:
        return status, {"Content-Type": "application/json"}, json.dumps(data).encode()

    def posts(self, path: str = "/register") -> int:
        return self.requests.count(("POST", path))

    def __enter__(self) -> FakePlatform:
        platform = self

        class Handler(BaseHTTPRequestHandler):
            def _answer(self, method: str) -> None:
                length = int(self.headers.get("content-length") or 0)
                body = self.rfile.read(length) if length else b""
                platform.requests.append((method, self.path))
                route = platform.routes.get((method, self.path))
                status, headers, payload = route(body) if route else (404, {}, b"not found")
                self.send_response(status)
                for name, value in headers.items():
                    self.send_header(name, value)
                self.send_header("Content-Length", str(len(payload)))
                self.end_headers()
                # the tool may stop reading (size limit): expected
                with contextlib.suppress(BrokenPipeError, ConnectionResetError):
                    self.wfile.write(payload)

            def do_GET(self) -> None:  # noqa: N802 - http.server's naming
                self._answer("GET")

            def do_POST(self) -> None:  # noqa: N802
                self._answer("POST")

            def log_message(self, *args: Any) -> None:
                pass

        self._server = ThreadingHTTPServer((self.host, self.port), Handler)
        self._thread = threading.Thread(target=self._server.serve_forever, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)


def create_link(tool: LiveServer, *args: str) -> str:
    made = shiplab_in_process(tool, "registration", "create-link", "--base-url", tool.url, *args)
    assert made.returncode == 0, made.stdout + made.stderr
    return made.stdout.splitlines()[0]


def lms_opens(link: str, config_url: str, token: str = "reg-token") -> str:
    """What an LMS opens: the pasted link with its own two parameters added."""
    separator = "&" if "?" in link else "?"
    return link + separator + urlencode({"openid_configuration": config_url,
                                         "registration_token": token})


def platforms_with(tool: LiveServer, issuer: str) -> list[dict[str, Any]]:
    listed = json.loads(shiplab_in_process(tool, "platforms", "list", "--json").stdout)
    return [p for p in listed if p["issuer"] == issuer]


