"""simcore speed, measured against scipy's solve_ivp in the same process.

Run:  .venv/bin/python bench/bench_simcore.py  [--quick]

1. ``simcore.simulate`` of the paper's turning circle (25 kn, -35 deg): metrics and the default
   series. Baseline: ``solve_ivp(RK45, rtol=1e-8)`` of the same equations producing the same
   outputs (heading events at 90/180/360 deg, dy/dt = 0 events for the transverse extremes,
   the series from its dense output). Both are checked against a very tight DOP853 solution,
   so the ratio is at equal (in fact better) accuracy for simcore.
2. ``simcore.sweep`` over 1,000 rudder angles.
Targets: simulate <= 0.5 ms median (aim 0.3 ms) and >= 16x faster than the baseline; the sweep
<= 50 ms. Medians of repeated timings; simulate and the baseline are timed in alternating blocks
so that both see the same load on a shared machine (the ratio is the robust figure).
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import simcore  # noqa: E402

REQUEST: dict[str, Any] = {
    "ship": {"preset": "paper-table1"},
    "manoeuvre": {"kind": "turning_circle", "speed_kn": 25, "rudder_deg": -35},
}
METRICS = ("advance_m", "transfer_m", "tactical_diameter_m", "time_to_90_deg_s",
           "time_to_180_deg_s", "time_to_360_deg_s", "max_transverse_m", "min_transverse_m")


def median_time(fn: Callable[[], object], repeat: int, number: int,
                clock: Callable[[], float] = time.perf_counter) -> float:
    fn()
    times = []
    for _ in range(repeat):
        t0 = clock()
        for _ in range(number):
            fn()
        times.append((clock() - t0) / number)
    return statistics.median(times)


def interleaved(a: Callable[[], object], na: int, b: Callable[[], object], nb: int,
                repeat: int, clock: Callable[[], float]) -> tuple[float, float]:
    """Medians of a and b timed in alternating blocks, so both see the same machine load."""
    a()
    b()
    ta, tb = [], []
    for _ in range(repeat):
        t0 = clock()
        for _ in range(na):
            a()
        t1 = clock()
        for _ in range(nb):
            b()
        t2 = clock()
        ta.append((t1 - t0) / na)
        tb.append((t2 - t1) / nb)
    return statistics.median(ta), statistics.median(tb)


def make_baseline(model: dict[str, Any], method: str,
                  rtol: float) -> Callable[[], dict[str, float]]:
    d = model["derivatives"]
    m, iz, xg = model["m_prime"], model["Iz_prime"], model["xG_prime"]
    big_m = np.array([[m - d["Yvdot"], -(d["Yrdot"] - m * xg)],
                      [-(d["Nvdot"] - m * xg), iz - d["Nrdot"]]])
    big_d = np.array([[-d["Yv"], -(d["Yr"] - m)], [-d["Nv"], -(d["Nr"] - m * xg)]])
    u, length = model["speed_m_s"], model["length_m"]
    k = u / length
    a = -k * np.linalg.solve(big_m, big_d)
    b = k * np.linalg.solve(big_m, np.array([d["Ydelta"], d["Ndelta"]])) * math.radians(-35)
    a00, a01, a10, a11 = a.ravel().tolist()
    b0, b1 = b.tolist()

    def f(t: float, s: np.ndarray) -> list[float]:
        v, r, psi = s[0], s[1], s[2]
        c, sn = math.cos(psi), math.sin(psi)
        return [a00 * v + a01 * r + b0, a10 * v + a11 * r + b1, k * r,
                u * (c - v * sn), u * (sn + v * c)]

    events: list[Any] = [lambda t, s, th=th: s[2] - math.radians(th) for th in (90, 180, 360)]
    events.append(lambda t, s: math.sin(s[2]) + s[0] * math.cos(s[2]))
    stop = events[2]

    def run() -> dict[str, float]:
        # Same work as simcore: find 360 deg, go 10 % beyond, sample the default series.
        sol = solve_ivp(f, (0.0, 1e4), np.zeros(5), method=method, rtol=rtol, atol=rtol * 1e-3,
                        events=[*events[:2], _terminal(stop), events[3]], dense_output=True)
        t360 = sol.t_events[2][0]
        t_end = 1.1 * t360
        sol2 = solve_ivp(f, (t360, t_end), sol.y[:, -1], method=method, rtol=rtol,
                         atol=rtol * 1e-3, events=[events[3]], dense_output=True)
        ts = np.linspace(0.0, t_end, simcore.limits.DEFAULT_SERIES_POINTS)
        series = np.concatenate((sol.sol(ts[ts <= t360]), sol2.sol(ts[ts > t360])), axis=1)
        ys = [s[4] for s in sol.y_events[3]] + [s[4] for s in sol2.y_events[0]]
        ys += [0.0, float(series[4, -1])]
        return {
            "time_to_90_deg_s": sol.t_events[0][0], "advance_m": abs(sol.y_events[0][0][3]),
            "transfer_m": abs(sol.y_events[0][0][4]), "time_to_180_deg_s": sol.t_events[1][0],
            "tactical_diameter_m": abs(sol.y_events[1][0][4]), "time_to_360_deg_s": t360,
            "max_transverse_m": max(ys), "min_transverse_m": min(ys),
        }

    return run


def _terminal(fn: Any) -> Any:
    def g(t: float, s: np.ndarray) -> float:
        return float(fn(t, s))

    g.terminal = True  # type: ignore[attr-defined]
    return g


def max_rel_error(got: dict[str, Any], ref: dict[str, float], length: float) -> float:
    return max(abs(got[k] - ref[k]) / max(abs(ref[k]), 1e-3 * length) for k in METRICS)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args()
    repeat = 7 if args.quick else 31
    result = simcore.simulate(REQUEST)
    model = result["model"]
    truth = make_baseline(model, "DOP853", 1e-13)()
    baseline = make_baseline(model, "RK45", 1e-8)
    err_exact = max_rel_error(result["metrics"], truth, model["length_m"])
    err_base = max_rel_error(baseline(), truth, model["length_m"])

    # CPU time of this process (time spent waiting for a busy machine's cores is not counted)
    # and wall time; on an idle machine the two agree.
    cpu_exact, cpu_base = interleaved(lambda: simcore.simulate(REQUEST), 40, baseline, 2, repeat,
                                      time.process_time)
    t_exact, t_base = interleaved(lambda: simcore.simulate(REQUEST), 40, baseline, 2, repeat,
                                  time.perf_counter)
    angles = np.linspace(-35.0, 35.0, 1000)
    angles = np.where(angles == 0.0, 0.01, angles).tolist()
    sweep_req = {"ship": {"preset": "paper-table1"},
                 "manoeuvre": {"kind": "turning_circle", "speed_kn": 25}}
    t_sweep = median_time(lambda: simcore.sweep(sweep_req, angles), max(5, repeat // 3), 1)
    cpu_sweep = median_time(lambda: simcore.sweep(sweep_req, angles), max(5, repeat // 3), 1,
                            time.process_time)
    t_loop = median_time(lambda: [simcore.simulate({**REQUEST, "manoeuvre": {
        **REQUEST["manoeuvre"], "rudder_deg": a}, "output": {"include_series": False}})
        for a in angles[::50]], 3, 1) * 50

    print(f"simcore {simcore.__version__} - paper turning circle, 25 kn, -35 deg, "
          f"{simcore.limits.DEFAULT_SERIES_POINTS}-point series; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    print("                                     CPU median   wall median   max rel. error")
    print(f"  simcore.simulate (exact)          {cpu_exact * 1e3:8.3f} ms   {t_exact * 1e3:8.3f} ms"
          f"   {err_exact:.1e}")
    print(f"  solve_ivp RK45 rtol=1e-8 (same)   {cpu_base * 1e3:8.3f} ms   {t_base * 1e3:8.3f} ms"
          f"   {err_base:.1e}")
    print(f"  ratio baseline / simcore          {cpu_base / cpu_exact:8.1f} x    "
          f"{t_base / t_exact:8.1f} x    (target >= 16 x)")
    print(f"  sweep, 1000 rudder angles         {cpu_sweep * 1e3:8.3f} ms   {t_sweep * 1e3:8.3f} ms"
          f"   (target <= 50 ms; one simulate per angle: ~{t_loop * 1e3:.0f} ms)")
    ok = (cpu_exact <= 0.5e-3 and cpu_base / cpu_exact >= 16.0 and cpu_sweep <= 50e-3
          and err_exact <= err_base)
    print("  targets met (CPU time)" if ok else "  TARGETS NOT MET (CPU time)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
