"""Every curl and JSON example of docs/api.md, run as printed against a live server.

The only change to a curl command is the server's address (the doc says 127.0.0.1:8000); the
token the grading example reads from ``$SHIPLAB_TOKEN`` is made with ``shiplab tokens create``.
A JSON block is a grade request (posted), an inline assignment (graded), a grade answer (the
real answer to the doc's grade request, but for its attempt id and the warnings it cuts short),
a problem document or one field error (reproduced from what it names); a block that is none of
these fails the test, so a new example must be runnable too.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.support.api import bearer, make_token
from tests.support.server import LiveServer

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "api.md"
DOC_URL = "http://127.0.0.1:8000"
FENCE = re.compile(r"^ *```(\w+)\n(.*?)^ *```", re.S | re.M)
PAPER_TURN = {"ship": {"preset": "paper-table1"},
              "manoeuvre": {"kind": "turning_circle", "speed_kn": 25, "rudder_deg": -35}}


def blocks(language: str) -> list[str]:
    return [body for lang, body in FENCE.findall(DOC.read_text(encoding="utf-8"))
            if lang == language]


def curl_blocks() -> list[str]:
    return [b for b in blocks("sh") if b.lstrip().startswith("curl ")]


@pytest.fixture(scope="module")
def token(module_server: LiveServer) -> str:
    return make_token(module_server, "DOC-EXAMPLES", "doc", ("grade", "simulate"))


def test_the_doc_has_examples() -> None:
    assert len(curl_blocks()) >= 2 and len(blocks("json")) >= 5


@pytest.mark.parametrize("command", curl_blocks())
def test_curl_example_works_as_printed(command: str, module_server: LiveServer, token: str,
                                       tmp_path: Path) -> None:
    result = subprocess.run(
        ["bash", "-c", command.replace(DOC_URL, module_server.url)], cwd=tmp_path,
        env={**os.environ, "SHIPLAB_TOKEN": token}, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    if " -si " in command:  # headers printed: the status line first
        head, _, body = result.stdout.partition("\n\n")
        assert re.match(r"HTTP/1\.1 2\d\d ", head), result.stdout[:500]
    else:
        body = result.stdout
    answer = json.loads(body)
    assert "status" not in answer, answer  # not a problem document


def _problem_example(example: dict[str, Any], server: LiveServer) -> None:
    # Reproduced by sending each field it names as 0 (below every range it shows).
    body = json.loads(json.dumps(PAPER_TURN))
    for error in example["errors"]:
        section, field = error["loc"]
        body[section][field] = 0
    real = httpx.post(f"{server.url}{example['instance']}", json=body).json()
    assert real == {**example, "type": real["type"]} and real["type"].endswith(example["type"])


def _field_error_example(example: dict[str, Any], server: LiveServer) -> None:
    # The too_many_steps error: the step and duration it quotes, fixed-step.
    found = re.search(r"dt_s = ([\d.]+) s .* duration_s = ([\d.]+) s", example["msg"])
    assert found, example
    body = {**PAPER_TURN, "manoeuvre": {**PAPER_TURN["manoeuvre"],
                                       "duration_s": float(found[2])},
            "solver": {"method": "fixed_step", "dt_s": float(found[1])}}
    real = httpx.post(f"{server.url}/api/v1/simulations", json=body).json()
    assert example in real["errors"], real


def _graded(server: LiveServer, token: str, payload: dict[str, Any]) -> dict[str, Any]:
    response = httpx.post(f"{server.url}/api/v1/grade", headers=bearer(token), json=payload,
                          timeout=60)
    assert response.status_code == 200, response.text
    return dict(response.json())


@pytest.mark.parametrize("text", blocks("json"))
def test_json_example_is_real(text: str, module_server: LiveServer, token: str) -> None:
    example = json.loads(text)  # printed examples are complete JSON (no "…")
    if "submission" in example:
        _graded(module_server, token, example)
    elif "request" in example:  # an inline assignment
        design = {p["path"]: p["min"] for p in example.get("parameters", [])}
        _graded(module_server, token, {"assignment": example,
                                       "submission": {"design": design}})
    elif "attempt_id" in example:  # the answer to the doc's grade request, all but its id
        request = next(json.loads(b) for b in blocks("json") if '"submission"' in b)
        real = _graded(module_server, token, request)
        # Warnings are printed cut short ("…"): each is the start of the real one.
        assert len(real["warnings"]) == len(example["warnings"])
        for printed, full in zip(example["warnings"], real["warnings"], strict=True):
            assert full.startswith(printed.removesuffix("…")), full
        same = {"attempt_id": example["attempt_id"], "warnings": example["warnings"]}
        assert {**real, **same} == example
    elif "status" in example:
        _problem_example(example, module_server)
    elif "loc" in example:
        _field_error_example(example, module_server)
    else:
        pytest.fail(f"an example the test does not know how to run: {text}")
