"""One tool server and one test platform per module (real HTTP on both sides)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.app.lti.flow import Pair, start_pair


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Pair]:
    started = start_pair(tmp_path_factory.mktemp("lti") / "var")
    try:
        yield started
    finally:
        started.tool.stop()
        started.platform.stop()
