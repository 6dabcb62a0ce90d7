"""``make run PORT=… HOST=…`` (README): the port and address reach ``shiplab serve``."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_run_passes_port_and_host_to_serve() -> None:
    # -n prints the recipe without running it (nor the install steps it depends on).
    planned = subprocess.run(["make", "-n", "run", "PORT=8081", "HOST=0.0.0.0"], cwd=ROOT,
                             capture_output=True, text=True, check=True, timeout=60).stdout
    serve = [line for line in planned.splitlines() if "shiplab serve" in line]
    assert serve == [".venv/bin/shiplab serve --host 0.0.0.0 --port 8081"], planned
    default = subprocess.run(["make", "-n", "run"], cwd=ROOT, capture_output=True, text=True,
                             check=True, timeout=60).stdout
    assert ".venv/bin/shiplab serve --host 127.0.0.1 --port 8000" in default.splitlines()
