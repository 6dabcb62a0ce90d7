"""A caller's deadline stops a running simulation (the server's timeout relies on it)."""

from __future__ import annotations

import time
from typing import Any

import pytest

import simcore

# 50,000 RK4 steps without a series: allowed, and about half a second of work.
LONG_FIXED_STEP: dict[str, Any] = {
    "ship": {"preset": "paper-table1"},
    "manoeuvre": {"kind": "zigzag", "speed_kn": 25, "rudder_deg": 10, "heading_deg": 10,
                  "duration_s": 6999.9},
    "solver": {"method": "fixed_step", "dt_s": 0.14, "scheme": "rk4"},
    "output": {"include_series": False},
}


def test_a_fixed_step_run_stops_at_the_deadline() -> None:
    # The whole run first: it completes without a deadline (so the deadline is what stops the
    # second one), and its time is the yardstick — a relative bound, not an absolute one, holds
    # on a loaded machine where everything is slower alike.
    started = time.monotonic()
    assert simcore.simulate(LONG_FIXED_STEP)["metrics"]["steps"] == 50_000
    whole_s = time.monotonic() - started
    started = time.monotonic()
    with simcore.deadline.until(started + whole_s / 10), pytest.raises(
            simcore.DeadlineExceeded):
        simcore.simulate(LONG_FIXED_STEP)
    assert time.monotonic() - started < whole_s / 2


def test_a_passed_deadline_stops_a_run_before_it_starts_and_is_scoped() -> None:
    request = {"ship": {"preset": "paper-table1"},
               "manoeuvre": {"kind": "turning_circle", "speed_kn": 25, "rudder_deg": -35}}
    with simcore.deadline.until(time.monotonic() - 1.0), pytest.raises(
            simcore.DeadlineExceeded):
        simcore.simulate(request)
    assert simcore.simulate(request)["metrics"]["advance_m"] > 0
