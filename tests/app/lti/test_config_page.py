"""``/lti/config`` is for administrators only (issue 8 item 7), over real HTTP.

An administrator is whoever can run ``shiplab admin login-link`` on the server; the link opens a
short browser session. Anonymous callers get a 403 page with no platform data. In dev the page
can create a registration link.
"""

from __future__ import annotations

import re

import httpx

from tests.app.lti.fake_lms import CONF_PATH, FakePlatform, lms_opens, platforms_with
from tests.app.lti.flow import Browser, Pair, shiplab_in_process
from tests.support.server import LiveServer


def login_link(tool: LiveServer) -> tuple[str, int]:
    made = shiplab_in_process(tool, "admin", "login-link", "--base-url", tool.url)
    assert made.returncode == 0, made.stdout
    url, details = made.stdout.splitlines()[:2]
    return url, int(re.match(r"link (\d+)", details).group(1))  # type: ignore[union-attr]


def test_anonymous_caller_sees_no_platform(pair: Pair) -> None:
    tool, platform = pair.tool, pair.platform
    for client in (httpx.Client(), Browser().client):
        page = client.get(f"{tool.url}/lti/config")
        assert page.status_code == 403
        assert platform.issuer not in page.text and platform.client_id not in page.text
        assert 'id="platforms"' not in page.text and "shiplab admin login-link" in page.text
    forged = httpx.get(f"{tool.url}/lti/config", headers={"cookie": "shiplab_admin=1.abc.def"})
    assert forged.status_code == 403 and platform.issuer not in forged.text


def test_admin_login_link_opens_the_page_once(pair: Pair) -> None:
    tool, platform = pair.tool, pair.platform
    url, link_id = login_link(tool)
    admin = Browser()
    opened = admin.get(url)
    assert opened.status_code == 303
    assert "HttpOnly" in opened.headers["set-cookie"]
    assert "SameSite=strict" in opened.headers["set-cookie"]
    page = admin.get(f"{tool.url}/lti/config")
    assert page.status_code == 200 and platform.issuer in page.text
    assert 'id="platforms"' in page.text

    reused = Browser().get(url)
    assert reused.status_code == 403 and "already been used" in reused.text
    assert platform.issuer not in reused.text

    assert shiplab_in_process(tool, "admin", "revoke", str(link_id)).returncode == 0
    after = admin.get(f"{tool.url}/lti/config")
    assert after.status_code == 403 and platform.issuer not in after.text


def test_dev_config_page_creates_a_registration_link(tool: LiveServer) -> None:
    admin = Browser()
    admin.get(login_link(tool)[0])
    form = {"issuer": "", "ttl_min": "5"}
    anonymous = httpx.post(f"{tool.url}/lti/config/registration-link", data=form,
                           headers={"origin": tool.url})
    assert anonymous.status_code == 403 and "srl_" not in anonymous.text
    cross_site = admin.post(f"{tool.url}/lti/config/registration-link", data=form,
                            headers={"origin": "http://evil.example"})
    assert cross_site.status_code == 403 and "srl_" not in cross_site.text
    bad = admin.post(f"{tool.url}/lti/config/registration-link",
                     data={"issuer": "http://a@b.example", "ttl_min": "5"},
                     headers={"origin": tool.url})
    assert bad.status_code == 400 and "user name or password" in bad.text

    made = admin.post(f"{tool.url}/lti/config/registration-link", data=form,
                      headers={"origin": tool.url})
    assert made.status_code == 200, made.text[:500]
    link = re.search(r'id="new-registration-link">([^<]+)<', made.text).group(1)  # type: ignore[union-attr]
    with FakePlatform() as lms:
        page = httpx.get(lms_opens(link.replace("&amp;", "&"), lms.url + CONF_PATH))
        assert page.status_code == 200, page.text
        assert len(platforms_with(tool, lms.issuer)) == 1
