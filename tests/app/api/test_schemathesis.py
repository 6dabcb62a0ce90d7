"""Property-based fuzzing of the whole OpenAPI schema with schemathesis (bounded to ~80 s).

Runs the ``st`` CLI against a live server with an autograder token, so the bearer-only
endpoints are exercised too. Checks: no 5xx, documented status codes and content types,
responses matching their schemas, schema-violating input refused.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.support.api import make_token
from tests.support.server import LiveServer

MAX_TIME_S = 80
CHECKS = ",".join([
    "not_a_server_error",
    "status_code_conformance",
    "content_type_conformance",
    "response_schema_conformance",
    "negative_data_rejection",
])


def _st() -> str:
    found = shutil.which("st", path=str(Path(sys.executable).parent))
    if found is None:
        pytest.fail("schemathesis CLI 'st' is not installed next to this Python (make install)")
    return found


def test_openapi_fuzzing_finds_no_server_errors(module_server: LiveServer, tmp_path: Path) -> None:
    token = make_token(module_server, "FUZZ", "schemathesis")
    result = subprocess.run(
        [_st(), "run", f"{module_server.url}/openapi.json", "--max-time", str(MAX_TIME_S),
         "--workers", "1", "--checks", CHECKS, "--header", f"Authorization: Bearer {token}",
         "--seed", "20261213", "--no-color"],
        cwd=tmp_path, capture_output=True, text=True, timeout=MAX_TIME_S + 60,
    )
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-6000:]
    assert "passed" in output
    # The app's catch-all handler logs "unhandled error" before answering 500.
    unhandled = [line for line in module_server.log().splitlines() if "unhandled error" in line]
    assert unhandled == [], module_server.log()[-4000:]
