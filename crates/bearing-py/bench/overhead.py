"""Measures what a call costs beyond the Rust core (not a test: timings depend on the host).

    python crates/bearing-py/bench/overhead.py

For each function: the wall time of the Python call and the time the library call itself took
(`bearing_dynamics._core._last_core_seconds()`, measured inside the extension around the Rust
call with the GIL released); their difference is the overhead of argument conversion, GIL
hand-over and building the result (freeing the result afterwards is not counted). Median and
95th percentile of 100 repeats, in microseconds.
"""

import pathlib
import time

import numpy as np

import bearing_dynamics as bd
from bearing_dynamics import _core

FS = 12_000.0
REPEATS = 100


def measure(label, fn):
    fn()
    total, core = [], []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        result = fn()
        total.append(time.perf_counter() - t0)
        core.append(_core._last_core_seconds())
        del result  # freeing the output is not part of the call
    total, core = np.array(total), np.array(core)
    over = total - core
    print(
        f"{label:38s} call {np.median(total) * 1e6:10.1f} us   core {np.median(core) * 1e6:10.1f} us"
        f"   overhead median {np.median(over) * 1e6:7.1f} us, p95 {np.percentile(over, 95) * 1e6:7.1f} us"
    )
    return over


def main():
    rng = np.random.default_rng(1)
    worst = 0.0
    for n in (1024, 120_000, 1_048_576):
        x = rng.standard_normal(n)
        cases = [
            ("spectrum", lambda: bd.spectrum(x, FS)),
            ("envelope_spectrum(band, squared)", lambda: bd.envelope_spectrum(x, FS, (2000.0, 5000.0), True)),
            ("welch_psd(1024)", lambda: bd.welch_psd(x, FS, 1024)),
            ("bandpass(order 4)", lambda: bd.bandpass(x, FS, 2000.0, 5000.0, 4)),
        ]
        if n >= 2**14:
            cases.append(("kurtogram(max_level 4)", lambda: bd.kurtogram(x, FS, 4)))
        print(f"n = {n}")
        for label, fn in cases:
            worst = max(worst, float(np.median(measure(label, fn))))
    g = {"n_balls": 9, "ball_diameter_m": 7.94e-3, "pitch_diameter_m": 3.904e-2}
    rec = np.load(pathlib.Path(__file__).resolve().parents[3] / "fixtures" / "recordings" / "cwru_130_or007_12k_de.npy")
    geometry = {"n_balls": 9, "ball_diameter_m": 7.94004e-3, "pitch_diameter_m": 3.903980e-2}
    worst = max(worst, float(np.median(measure("diagnose(2 s CWRU excerpt)", lambda: bd.diagnose(rec, FS, geometry, 1796.0)))))
    # frequencies() does no heavy work and keeps the GIL: its whole call is the overhead bound.
    calls = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        bd.frequencies(g, 1797.0)
        calls.append(time.perf_counter() - t0)
    print(f"{'frequencies(dict)':38s} call {np.median(calls) * 1e6:10.1f} us (all of it glue)")
    worst = max(worst, float(np.median(calls)))
    scen = "(transient_s: 0.0, duration_s: 0.01, output_rate_hz: 1e5)"
    over = []
    for _ in range(20):
        t0 = time.perf_counter()
        r = bd.simulate(scen, channels=["t", "x", "y", "vx", "vy", "ax", "ay"])
        over.append(time.perf_counter() - t0 - r["run"]["wall_time_s"])
    print(f"{'simulate(10 ms, 7 channels)':38s} core {r['run']['wall_time_s'] * 1e6:10.1f} us"
          f"   overhead median {np.median(over) * 1e6:7.1f} us")
    worst = max(worst, float(np.median(over)))
    # sweep(): a 4-case grid of 10 ms records; the core is the whole library run (grid expansion,
    # threads, every case), the overhead parsing nothing (a dict in) and the dict of columns out.
    sweep = {
        "base": {"Inline": {"transient_s": 0.0, "duration_s": 0.01, "output_rate_hz": 1e5,
                            "faults": [{"OutOfBalance": {"amplitude_n": 50.0}}]}},
        "grid": [{"name": "f_ce_n", "path": "faults.0.amplitude_n", "values": [1.0, 10.0, 100.0, 200.0]}],
    }
    worst = max(worst, float(np.median(measure("sweep(4 cases, 10 ms, 2 jobs)", lambda: bd.sweep(sweep, jobs=2)))))
    print(f"largest median overhead: {worst * 1e6:.1f} us")


if __name__ == "__main__":
    main()
