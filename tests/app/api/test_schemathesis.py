"""Property-based fuzzing of the whole OpenAPI schema with schemathesis, bounded.

Runs the ``st`` CLI against a live server with an autograder token, so the bearer-only
endpoints are exercised too: every operation of the schema, every phase the installed
schemathesis has (examples, coverage, fuzzing, stateful), positive and negative data, at most
``MAX_EXAMPLES`` cases per operation and phase within ``MAX_TIME_S``.

Every check is on (``SCHEMATHESIS_CONFIG``): no 5xx, documented status codes, content types and
headers, responses matching their schemas, schema-violating input refused, a 405 naming every
method of the path, and schema-valid input accepted, except for the POST bodies: those have
constraints JSON Schema cannot state (beam < length, a request's work bounds, a stable set of
derivatives, an Idempotency-Key replayed with another body), which tests/app/api/
test_openapi_contract.py checks case by case instead. The course listing is called with the
token's own course key.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.support.api import make_token
from tests.support.server import LiveServer

MAX_EXAMPLES = 50
MAX_TIME_S = 60
SCHEMATHESIS_CONFIG = """\
[checks]
enabled = true

[[operations]]
include-method = "POST"
checks.positive_data_acceptance.enabled = false

# The token's own course, so the course listing is fuzzed past its 403 (its 200 pages too).
[[operations]]
include-path = "/api/v1/courses/{course_key}/runs"
parameters = { "path.course_key" = "FUZZ" }
"""


def _st() -> str:
    found = shutil.which("st", path=str(Path(sys.executable).parent))
    if found is None:
        pytest.fail("schemathesis CLI 'st' is not installed next to this Python (make install)")
    return found


@pytest.fixture(scope="module")
def fuzz_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    """A server of its own with the per-identity rate limits off: the fuzzer sends hundreds of
    POSTs a minute with one token, and a 429 for each would leave the bodies untested."""
    server = LiveServer(data_dir=tmp_path_factory.mktemp("fuzz") / "var",
                        env={"SHIPLAB_RATE_LIMIT_SIMULATIONS": "0",
                             "SHIPLAB_RATE_LIMIT_GRADES": "0"}).start()
    try:
        yield server
    finally:
        server.stop()


def test_openapi_fuzzing_finds_no_server_errors_and_no_mismatch(
        fuzz_server: LiveServer, tmp_path: Path) -> None:
    token = make_token(fuzz_server, "FUZZ", "schemathesis")
    (tmp_path / "schemathesis.toml").write_text(SCHEMATHESIS_CONFIG)
    result = subprocess.run(
        [_st(), "run", f"{fuzz_server.url}/openapi.json",
         "--max-examples", str(MAX_EXAMPLES), "--max-time", str(MAX_TIME_S),
         "--workers", "1", "--header", f"Authorization: Bearer {token}",
         "--seed", "20261213", "--no-color"],
        cwd=tmp_path, capture_output=True, text=True, timeout=MAX_TIME_S + 60,
    )
    output = result.stdout + result.stderr
    assert result.returncode == 0, output[-6000:]
    assert "Configuration:    " in output and "schemathesis.toml" in output
    selected = next(line for line in output.splitlines() if "Selected:" in line)
    total = selected.split("/")[-1].strip()
    assert selected.strip() == f"Selected: {total}/{total}"  # the whole API, nothing filtered
    assert f"Tested: {total}" in output
    assert " passed" in output and "failed" not in output.split("SUMMARY")[-1]
    # The app's catch-all handler logs "unhandled error" before answering 500.
    unhandled = [line for line in fuzz_server.log().splitlines() if "unhandled error" in line]
    assert unhandled == [], fuzz_server.log()[-4000:]
