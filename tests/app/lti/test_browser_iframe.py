"""A real browser (Debian Chromium via Playwright) launching ShipLab inside an iframe of an LMS
page on another site, with third-party cookies blocked.

The LMS (test platform) is served on 127.0.0.2 and the tool on 127.0.0.1: two different sites
(IP hosts have no registrable domain), both loopback. Chromium blocks unpartitioned third-party
cookies by default; to show that the launch does not depend on any cookie surviving in the frame,
the tool's ``Set-Cookie`` headers are also removed from every response loaded in a sub-frame
(what a browser dropping partitioned cookies too would do). Two paths:

- the LMS offers LTI platform storage (postMessage ``lti.put_data``/``lti.get_data``): the lab
  opens in the iframe;
- it does not: pylti1p3's cookie check offers "open in a new window", and the lab opens there.
"""

from __future__ import annotations

import time

import pytest

from tests.app.lti.flow import Pair
from tests.support.lti_platform import LEARNER, LaunchSpec


@pytest.fixture
def cross_site(pair: Pair) -> Pair:
    assert pair.platform.host != "127.0.0.1"  # another site than the tool
    return pair



def strip_frame_cookies(context: object, tool_url: str) -> list[str]:
    """Drop Set-Cookie from every tool response shown in a sub-frame; returns what was dropped."""
    dropped: list[str] = []

    def handle(route) -> None:  # type: ignore[no-untyped-def]
        request = route.request
        try:
            framed = request.frame.parent_frame is not None
        except Exception:  # noqa: BLE001 - a new window's first request has no frame yet
            framed = False
        if not framed:
            route.continue_()
            return
        try:
            response = route.fetch(max_redirects=0)
            headers = {k: v for k, v in response.headers.items() if k.lower() != "set-cookie"}
            if len(headers) != len(response.headers):
                dropped.append(request.url)
            route.fulfill(response=response, headers=headers)
        except Exception as exc:  # noqa: BLE001
            # The browser abandoned this request (its frame navigated on): nothing to deliver.
            if "disposed" not in str(exc) and "closed" not in str(exc):
                raise

    context.route(f"{tool_url}/**", handle)  # type: ignore[attr-defined]
    return dropped


def assignment_spec(user: str) -> LaunchSpec:
    return LaunchSpec(user_id=user, roles=[LEARNER], resource_link_id=f"browser-{user}",
                      name=f"Browser {user}", custom={"shiplab_assignment": "paper-turning-circle"})


def launch_in_frame(pair: Pair, browser, user: str, storage: str):  # type: ignore[no-untyped-def]
    """The LMS course page with the tool's iframe, cookies stripped; waits for the assignment."""
    tool, platform = pair.tool, pair.platform
    context = browser.new_context()
    dropped = strip_frame_cookies(context, tool.url)
    page = context.new_page()
    hint = platform.launch_url(assignment_spec(user)).split("hint=")[1]
    page.goto(f"{platform.url}/course?hint={hint}&storage={storage}")
    frame = page.frame_locator("#tool")
    frame.locator("h1").filter(has_text="Turning circle").wait_for(timeout=20000)
    inner = page.frame("tool")
    assert inner is not None and "/lti/assignment" in inner.url
    content = inner.content()
    assert "State not found" not in content and f"Browser {user}" in content
    assert dropped, "the tool tried to set cookies in the frame and they were dropped"
    return context, page, frame, inner


def test_iframe_launch_uses_platform_storage_without_cookies(cross_site: Pair, browser) -> None:  # type: ignore[no-untyped-def]
    tool = cross_site.tool
    context, page, frame, inner = launch_in_frame(cross_site, browser, "ps", "parent")
    # third-party cookies really are unavailable in this frame
    assert inner.evaluate("() => { document.cookie = 'probe=1; SameSite=None; Secure';"
                          " return document.cookie.includes('probe'); }") is False

    # the lab opens from the assignment page, still as this student (token, not cookie)
    frame.locator("a", has_text="Lab").first.click()
    frame.locator("#lab-form").wait_for(timeout=20000)
    frame.locator("#preset-select").select_option("paper-table1")
    frame.locator("#preset-load").click()  # a GET form: the token rides in a hidden input
    frame.locator("#preset-select option[value=paper-table1][selected]").wait_for(
        state="attached", timeout=20000)
    frame.locator("#run-button").click()
    deadline = time.monotonic() + 30
    while "/runs/" not in (page.frame("tool").url if page.frame("tool") else ""):
        assert time.monotonic() < deadline, (page.frame("tool").url,
                                             page.frame("tool").content()[:3000])
        page.wait_for_timeout(100)
    inner = page.frame("tool")
    assert inner is not None and "lt=" in inner.url
    import sqlite3

    with sqlite3.connect(tool.data_dir / "shiplab.db") as db:
        owners = db.execute("select o.user_id from runs r join owners o on o.id = r.owner_id"
                            ).fetchall()
    assert ("ps",) in owners
    context.close()


def test_storage_frame_named_by_lti_capabilities_is_used(cross_site: Pair, browser) -> None:  # type: ignore[no-untyped-def]
    """The platform answers lti.capabilities with a post_message_forwarding frame and answers
    no storage message itself: the launch works only by following the capabilities answer."""
    context, _, _, _ = launch_in_frame(cross_site, browser, "fw", "forwarding")
    context.close()


def test_without_platform_storage_the_new_window_fallback_works(cross_site: Pair,  # type: ignore[no-untyped-def]
                                                               browser) -> None:
    tool, platform = cross_site.tool, cross_site.platform
    context = browser.new_context()
    strip_frame_cookies(context, tool.url)
    page = context.new_page()
    hint = platform.launch_url(assignment_spec("nw")).split("hint=")[1]
    page.goto(f"{platform.url}/course?hint={hint}&storage=none")
    frame = page.frame_locator("#tool")
    link = frame.locator("#lti1p3-new-tab-link")
    link.wait_for(timeout=20000)
    with context.expect_page() as popup_info:
        link.click()
    popup = popup_info.value
    popup.locator("h1").filter(has_text="Turning circle").wait_for(timeout=20000)
    assert "/lti/assignment" in popup.url
    assert "State not found" not in popup.content() and "Browser nw" in popup.content()
    context.close()
