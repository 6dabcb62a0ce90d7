"""Headers and plain-HTTP behaviour of the pages: CSP, caching, gzip, escaping, 404s."""

from __future__ import annotations

import re

import httpx
import pytest

from tests.support.api import count_rows
from tests.support.server import LiveServer

pytestmark = pytest.mark.timeout(60)


def client(server: LiveServer) -> httpx.Client:
    return httpx.Client(base_url=server.url, follow_redirects=False, timeout=30)


def test_pages_carry_a_strict_csp(web_server: LiveServer) -> None:
    with client(web_server) as http:
        response = http.get("/")
    assert response.status_code == 200
    csp = response.headers["content-security-policy"]
    assert "default-src 'self'" in csp
    assert "script-src 'self';" in csp  # no 'unsafe-inline' for scripts
    # From SHIPLAB_WEB_FRAME_ANCESTORS in the server fixture:
    assert "frame-ancestors 'self' https://lms.example.edu" in csp
    # No inline script anywhere in the page: every <script> has a src or is a JSON data block.
    for tag in re.findall(r"<script\b[^>]*>", response.text):
        assert "src=" in tag or 'type="application/json"' in tag, tag


def test_static_files_are_versioned_cached_and_gzipped(web_server: LiveServer) -> None:
    with client(web_server) as http:
        page = http.get("/?preset=paper-table1").text
        urls = re.findall(r'(?:href|src)="(/static/[^"]+\?v=[0-9a-f]{12})"', page)
        assert any("lab.css" in u for u in urls)
        css = http.get(next(u for u in urls if "lab.css" in u), headers={"accept-encoding": "gzip"})
        assert css.status_code == 200
        assert "immutable" in css.headers["cache-control"]
        assert css.headers.get("content-encoding") == "gzip"
        stale = http.get("/static/css/lab.css?v=000000000000")
        assert stale.headers["cache-control"] == "no-cache"


def test_plotly_is_served_locally(web_server: LiveServer) -> None:
    with client(web_server) as http:
        response = http.get("/static/vendor/plotly-basic.min.js")
    assert response.status_code == 200, "run `make install` to copy the Plotly bundle"
    assert "plotly" in response.text[:2000].lower()


def test_form_post_redirects_to_the_run(web_server: LiveServer) -> None:
    with client(web_server) as http:
        form = {
            "ship.preset": "paper-table1", "manoeuvre.kind": "turning_circle",
            "manoeuvre.speed_kn": "25", "manoeuvre.rudder_deg": "-35", "model": "linear",
        }
        response = http.post("/runs", data=form)
        assert response.status_code == 303
        assert re.fullmatch(r"/runs/\d+", response.headers["location"])
        page = http.get(response.headers["location"])
        assert page.status_code == 200
        assert "tactical_diameter_m" in page.text


def test_typed_input_is_escaped(web_server: LiveServer) -> None:
    evil = '"><script>alert(1)</script>'
    with client(web_server) as http:
        response = http.post("/runs", data={"ship.preset": "paper-table1",
                                            "manoeuvre.kind": "turning_circle",
                                            "manoeuvre.speed_kn": evil, "model": "linear"})
    assert response.status_code == 422
    assert "<script>alert(1)</script>" not in response.text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in response.text


def test_unknown_preset_and_run_are_readable_404s(web_server: LiveServer) -> None:
    with client(web_server) as http:
        assert http.get("/?preset=no-such-ship").status_code == 404
        for path in ("/runs/999999", "/runs/abc", "/runs/999999/series.csv", "/?rerun=999999"):
            response = http.get(path)
            assert response.status_code == 404, path
        assert "text/html" in http.get("/runs/abc").headers["content-type"]


def test_bad_manoeuvre_kind_is_a_field_message(web_server: LiveServer) -> None:
    with client(web_server) as http:
        response = http.post("/runs", data={"ship.preset": "paper-table1",
                                            "manoeuvre.kind": "barrel_roll", "model": "linear"})
    assert response.status_code == 422
    assert 'id="f-manoeuvre-kind-error"' in response.text


def test_a_mere_visit_creates_no_guest(web_server: LiveServer) -> None:
    with client(web_server) as http:
        for path in ("/", "/?preset=paper-table1", "/runs", "/runs/1"):
            response = http.get(path)
            assert "set-cookie" not in response.headers, path
        # Starting a run is what makes a guest (signed session cookie).
        response = http.post("/runs", data={"ship.preset": "paper-table1",
                                            "manoeuvre.kind": "turning_circle",
                                            "manoeuvre.speed_kn": "25", "model": "linear"})
        assert response.status_code == 303
        assert "shiplab_session=" in response.headers["set-cookie"]


RUN_FORM = {"ship.preset": "paper-table1", "manoeuvre.kind": "turning_circle",
            "manoeuvre.speed_kn": "25", "manoeuvre.rudder_deg": "-35", "model": "linear"}


@pytest.mark.parametrize("headers", [
    {"Sec-Fetch-Site": "cross-site", "Origin": "https://evil.example"},
    {"Sec-Fetch-Site": "same-site", "Origin": "https://other.lab.example"},
    {"Origin": "https://evil.example"},  # a browser without Sec-Fetch-* headers
], ids=["cross-site", "same-site", "origin-only"])
def test_a_form_posted_from_another_site_is_refused_and_stores_nothing(
        web_server: LiveServer, headers: dict[str, str]) -> None:
    with client(web_server) as http:
        assert http.post("/runs", data=RUN_FORM).status_code == 303  # the victim's session
        before = count_rows(web_server, "runs")
        forged = http.post("/runs", data=RUN_FORM, headers=headers)
        assert forged.status_code == 403 and "another site" in forged.text
        assert count_rows(web_server, "runs") == before
        own = http.post("/runs", data=RUN_FORM, headers={
            "Sec-Fetch-Site": "same-origin", "Origin": web_server.url})
        assert own.status_code == 303
        plain = http.post("/runs", data=RUN_FORM, headers={"Origin": web_server.url})
        assert plain.status_code == 303
        assert count_rows(web_server, "runs") == before + 2
