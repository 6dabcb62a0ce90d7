"""Shared fixtures. ``live_server`` gives a real HTTP server on a fresh SQLite file."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.support.server import LiveServer


@pytest.fixture
def live_server(tmp_path: Path) -> Iterator[LiveServer]:
    server = LiveServer(data_dir=tmp_path / "var").start()
    try:
        yield server
    finally:
        server.stop()
