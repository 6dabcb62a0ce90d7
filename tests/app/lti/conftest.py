"""One tool server and one test platform per module (real HTTP on both sides)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from tests.app.lti.flow import Pair, start_pair


# Short retry delays so that outbox retries happen within a test (production default: 2 s base).
FAST_OUTBOX = {"SHIPLAB_LTI_OUTBOX_RETRY_BASE_S": "0.2", "SHIPLAB_LTI_OUTBOX_MAX_TRIES": "3",
               "SHIPLAB_LTI_OUTBOX_POLL_S": "0.2"}


@pytest.fixture(scope="module")
def pair(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Pair]:
    started = start_pair(tmp_path_factory.mktemp("lti") / "var", env=FAST_OUTBOX)
    try:
        yield started
    finally:
        started.tool.stop()
        started.platform.stop()
