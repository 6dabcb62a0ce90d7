"""What the results page tells students about the science: IMO verdicts, stability, advice."""

from __future__ import annotations

import re

import httpx
import pytest

from tests.support.server import LiveServer

pytestmark = pytest.mark.timeout(60)


def run_page(server: LiveServer, **fields: str) -> str:
    form = {"ship.preset": "paper-table1", "manoeuvre.kind": "turning_circle",
            "manoeuvre.speed_kn": "25", "model": "linear", **fields}
    with httpx.Client(base_url=server.url, follow_redirects=False, timeout=30) as http:
        response = http.post("/runs", data=form)
        assert response.status_code == 303, response.text
        page = http.get(response.headers["location"])
        assert page.status_code == 200
        return page.text


def criteria_table(html: str) -> str:
    match = re.search(r'<table id="criteria-table">(.*?)</table>', html, re.S)
    assert match, "no criteria table"
    return match.group(1)


def test_a_10_deg_turn_shows_imo_turning_criteria_as_not_applicable(
        web_server: LiveServer) -> None:
    # The rudder-area design assignment runs this turn: its TD is over 5 L, yet no IMO verdict.
    table = criteria_table(run_page(web_server, **{"manoeuvre.rudder_deg": "-10"}))
    assert table.count('class="badge na"') == 2
    assert "badge fail" not in table and "badge pass" not in table
    assert "maximum rudder angle (35 deg)" in table


def test_a_35_deg_turn_is_judged(web_server: LiveServer) -> None:
    table = criteria_table(run_page(web_server, **{"manoeuvre.rudder_deg": "-35"}))
    assert "badge na" not in table
    assert table.count('class="badge pass"') + table.count('class="badge fail"') == 2
