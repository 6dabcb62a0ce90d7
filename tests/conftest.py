"""Shared fixtures. ``live_server`` gives a real HTTP server on a fresh SQLite file.

``module_server`` is one server for a whole test module (cheaper; tests isolate themselves by
using their own httpx client, i.e. their own guest session, or their own course/token).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.support.browser import CHROMIUM, CHROMIUM_ARGS
from tests.support.server import LiveServer


@pytest.fixture
def live_server(tmp_path: Path) -> Iterator[LiveServer]:
    server = LiveServer(data_dir=tmp_path / "var").start()
    try:
        yield server
    finally:
        server.stop()


@pytest.fixture(scope="module")
def module_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    server = LiveServer(data_dir=tmp_path_factory.mktemp("server") / "var").start()
    try:
        yield server
    finally:
        server.stop()


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    """One Chromium per test module, from one shared fixture.

    Playwright's sync API runs an event loop in the test thread while its driver is alive: a
    second driver (web tests' and LTI tests' own) cannot start beside it, and nothing after it may
    call ``asyncio.run``. Module scope starts and stops it around the browser modules only."""
    if not CHROMIUM.exists():
        pytest.fail("Debian's Chromium is missing: apt-get install -y chromium (see .ci/run)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        chromium = playwright.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield chromium
        finally:
            chromium.close()
