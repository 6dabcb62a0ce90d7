"""The cookieless launch over plain HTTP: LTI platform storage instead of the state cookie.

The browser here keeps no cookies at all. The tool's login page hands the browser a binding
secret to store in the platform's frame (``lti.put_data``); after the launch the tool asks for it
back (``lti.get_data``) and only a matching secret opens the session. The browser test does the
postMessage part for real; this one checks the server side of it, including mismatches.
"""

from __future__ import annotations

import html
import re

from tests.app.lti.flow import Browser, Pair, form_fields, token_of
from tests.support.lti_platform import LEARNER, LaunchSpec


def data_attr(page: str, name: str) -> str:
    return html.unescape(re.search(rf'data-{name}="([^"]*)"', page).group(1))  # type: ignore


def storage_login(pair: Pair, user: str) -> tuple[Browser, str, str, dict[str, str]]:
    browser = Browser(keep_cookies=False)  # third-party cookies blocked, partitioned ones too
    spec = LaunchSpec(user_id=user, roles=[LEARNER], storage_target="_parent",
                      resource_link_id=f"ps-{user}",
                      custom={"shiplab_assignment": "paper-turning-circle"})
    start = browser.get(pair.platform.launch_url(spec))
    assert "lti_storage_target=_parent" in start.headers["location"]
    login_page = browser.get(start.headers["location"])
    assert login_page.status_code == 200  # a page that talks to the platform, not a redirect
    auth_url, state = data_attr(login_page.text, "auth-url"), data_attr(login_page.text, "state")
    binding = data_attr(login_page.text, "binding")
    assert data_attr(login_page.text, "platform-origin") == pair.platform.url
    action, fields = form_fields(browser.get(auth_url).text)
    launched = browser.post(action, data=fields)
    assert launched.status_code == 200 and 'id="lti-confirm"' in launched.text
    assert "lt=" not in launched.text.split("launch-token.js")[0]  # no session yet
    return browser, state, binding, fields


def test_binding_from_platform_storage_opens_the_session_once(pair: Pair) -> None:
    browser, state, binding, _ = storage_login(pair, "storage-ok")
    confirmed = browser.post(f"{pair.tool.url}/lti/launch/confirm",
                             data={"state": state, "binding": binding})
    assert confirmed.status_code == 303
    location = confirmed.headers["location"]
    assert "/lti/assignment?" in location
    assert "Turning circle" in browser.get(location).text
    assert token_of(location)
    again = browser.post(f"{pair.tool.url}/lti/launch/confirm",
                         data={"state": state, "binding": binding})
    assert 400 <= again.status_code < 500 and "lt=" not in again.headers.get("location", "")


def test_wrong_or_missing_binding_is_a_state_mismatch(pair: Pair) -> None:
    browser, state, binding, fields = storage_login(pair, "storage-bad")
    wrong = browser.post(f"{pair.tool.url}/lti/launch/confirm",
                         data={"state": state, "binding": binding[::-1]})
    assert wrong.status_code == 401 and "state mismatch" in wrong.text
    missing = browser.post(f"{pair.tool.url}/lti/launch/confirm", data={"state": state})
    assert missing.status_code == 400
    unknown = browser.post(f"{pair.tool.url}/lti/launch/confirm",
                           data={"state": "state-unknown", "binding": binding})
    assert unknown.status_code == 400
    # the launch itself cannot be replayed to get a second chance
    replay = browser.post(f"{pair.tool.url}/lti/launch", data=fields)
    assert 400 <= replay.status_code < 500
