"""/docs (Swagger UI) and /redoc (ReDoc) draw the API in a real Chromium, from the lab's own host.

The ``page`` fixture fails the test on any CSP violation, script error or request to another host
(FastAPI's default pages load both from a CDN that the CSP refuses: they were blank).
"""

from __future__ import annotations

from typing import Any

import pytest

from tests.app.web.conftest import screenshot

pytestmark = pytest.mark.timeout(120)


def test_swagger_ui_renders_the_operations(page: Any) -> None:
    page.goto("/docs")
    page.wait_for_selector(".opblock", timeout=20_000)
    summaries = page.locator(".opblock-summary-path").all_inner_texts()
    assert any("/api/v1/simulations" in text for text in summaries), summaries
    screenshot(page, "api-docs-swagger")


def test_redoc_renders_the_operations(page: Any) -> None:
    page.goto("/redoc")
    page.wait_for_selector("[data-section-id^='operation/']", timeout=30_000)
    assert "ShipLab" in page.locator("h1").first.inner_text()
    assert page.locator("[data-section-id^='operation/']").count() > 3
    screenshot(page, "api-docs-redoc")
