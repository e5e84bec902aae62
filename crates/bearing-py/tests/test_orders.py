"""diagnose() through a changing speed (issue 25): a tachometer, a speed profile (arrays or a
file) and speed="auto", against the known run-up of a synthetic record, the constant-speed
result, and the CLI."""

import json

import numpy as np
import pytest

import bearing_dynamics as bd
from conftest import DATA

GEOMETRY = DATA / "cwru_6205.ron"
FS = 12_000.0
SECONDS = 4.0


def turns(t):
    """A 2:1 run-up, 900 -> 1800 rpm over 4 s: theta = 15 t + 1.875 t^2 turns."""
    return 15.0 * t + 1.875 * t * t


def truth_rpm(t):
    return 900.0 + 225.0 * t


def run_up(rng, fault=True):
    """Impacts at the 6205's outer-race fault order (each 0.5 % early or late) ringing at 3 kHz,
    shaft lines at orders 1 and 2, noise; and a 1-pulse/rev tachometer of the same angle."""
    n = int(SECONDS * FS)
    t = np.arange(n) / FS
    th = turns(t)
    x = 0.3 * (rng.random(n) - 0.5) + 0.4 * np.cos(2 * np.pi * th) + 0.2 * np.cos(4 * np.pi * th)
    if fault:
        order = bd.frequencies(GEOMETRY, 60.0)["bpfo_hz"]
        ring_t = np.arange(int(0.006 * FS)) / FS
        ring = np.exp(-ring_t * 800.0) * np.sin(2 * np.pi * 3000.0 * ring_t)
        for k in range(int(turns(SECONDS) * order)):
            target = (k + 0.01 * (rng.random() - 0.5)) / order
            tk = (-15.0 + np.sqrt(225.0 + 7.5 * target)) / 3.75
            i = int(np.ceil(tk * FS))
            m = min(len(ring), n - i)
            if m > 0:
                x[i : i + m] += ring[:m]
    tacho = np.where(np.mod(th, 1.0) < 0.5, 5.0, 0.0)
    return x, tacho


def present(d):
    return [v["fault"] for v in d["verdicts"] if v["status"] == "present"]


def test_tachometer_speed_matches_the_run_up_and_finds_the_fault(rng):
    x, tacho = run_up(rng)
    d = bd.diagnose(x, FS, GEOMETRY, tacho=tacho, ppr=1)
    assert present(d) == ["outer_race"], d["verdicts"]
    s = d["speed"]
    assert s["source"] == "tachometer" and s["order_domain"] is True
    # The pulses are at theta = 1, 2, ..., 89 turns; before the first and after the last the
    # angle follows the parabola through the three nearest pulses (exact on a ramp), so the range
    # is the truth's at the record's ends, to the pulse times' error (a square wave's edge read to
    # half a sample, 42 us of a 66 ms period, amplified by the extrapolation).
    t_end = (len(x) - 1) / FS
    assert s["speed_min_rpm"] == pytest.approx(900.0, rel=5e-3)
    assert s["speed_max_rpm"] == pytest.approx(truth_rpm(t_end), rel=5e-3)
    assert s["speed_mean_rpm"] == pytest.approx(60.0 * turns(SECONDS) / SECONDS, rel=2e-3)
    pulses, missing, spurious = s["tacho_pulses"]
    assert abs(pulses - turns(SECONDS)) <= 1 and missing == 0 and spurious == 0
    # In orders: BPFO of the 6205 is 3.5848 x shaft, the line found there, the reason in orders.
    v = next(v for v in d["verdicts"] if v["fault"] == "outer_race")
    assert d["frequencies"]["bpfo_hz"] == pytest.approx(3.5848, abs=1e-3)
    assert v["measured_hz"] == pytest.approx(v["fundamental_hz"], rel=5e-3)
    assert "orders" in v["reason"] and "Hz" not in v["reason"], v["reason"]
    # At the mean speed in time the smeared lines are missed.
    assert "outer_race" not in present(bd.diagnose(x, FS, GEOMETRY, s["speed_mean_rpm"]))


def test_speed_profile_arrays_and_file_agree(rng, tmp_path):
    x, _ = run_up(rng)
    table = (np.array([0.0, SECONDS]), np.array([900.0, 1800.0]))
    d = bd.diagnose(x, FS, GEOMETRY, speed_profile=table)
    assert present(d) == ["outer_race"]
    assert d["speed"]["source"] == "profile"
    # A table is exact: 900 rpm at x[0], the ramp at the last sample.
    assert d["speed"]["speed_min_rpm"] == pytest.approx(900.0, rel=1e-12)
    assert d["speed"]["speed_max_rpm"] == pytest.approx(truth_rpm((len(x) - 1) / FS), rel=1e-12)
    f = tmp_path / "profile.csv"
    f.write_text("time_s,speed_rpm\n0,900\n4,1800\n")
    assert bd.diagnose(x, FS, GEOMETRY, speed_profile=f) == d
    assert bd.diagnose(x, FS, GEOMETRY, speed_profile=str(f)) == d


def test_constant_profile_is_the_constant_speed_result(rng):
    x, _ = run_up(rng, fault=False)
    a = bd.diagnose(x, FS, GEOMETRY, 1500.0)
    b = bd.diagnose(x, FS, GEOMETRY, speed_profile=([0.0, 10.0], [1500.0, 1500.0]))
    c = bd.diagnose(x, FS, GEOMETRY, speed=1500.0)
    assert json.dumps(a, sort_keys=True, default=str) == json.dumps(b, sort_keys=True, default=str)
    assert json.dumps(a, sort_keys=True, default=str) == json.dumps(c, sort_keys=True, default=str)
    assert "speed" not in a


def test_speed_auto_tracks_the_run_up(rng):
    x, _ = run_up(rng)
    d = bd.diagnose(x, FS, GEOMETRY, speed="auto", speed_range=(600.0, 2400.0))
    s = d["speed"]
    assert s["source"] == "tracked" and s["uncertainty_rpm"] > 0.0
    assert s["speed_min_rpm"] == pytest.approx(900.0, rel=0.01)
    assert s["speed_max_rpm"] == pytest.approx(truth_rpm((len(x) - 1) / FS), rel=0.01)
    assert present(d) == ["outer_race"]


def test_order_spectrum_is_returned_in_orders(rng):
    x, tacho = run_up(rng)
    d = bd.diagnose(x, FS, GEOMETRY, tacho=tacho, return_spectrum=True)
    es = d["envelope_spectrum"]
    assert "frequencies_hz" not in es and es["orders"].shape == es["amplitude"].shape
    window = (es["orders"] > 3.4) & (es["orders"] < 3.8)
    assert es["orders"][window][es["amplitude"][window].argmax()] == pytest.approx(3.5848, rel=5e-3)


def test_same_numbers_as_the_cli_with_a_tachometer(rng, cli, tmp_path):
    x, tacho = run_up(rng)
    rec = tmp_path / "runup.npy"
    np.save(rec, np.stack([x, tacho], axis=1))
    report = cli.json(
        "diagnose", rec, "--fs", "12000", "--column", "0", "--tacho", "1", "--ppr", "1",
        "--bearing", GEOMETRY,
    )
    d = bd.diagnose(x, FS, GEOMETRY, tacho=tacho, ppr=1)
    assert json.loads(json.dumps(d)) == report


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({}, ValueError, "exactly one speed source"),
        ({"rpm": 1500.0, "speed": "auto"}, ValueError, "exactly one speed source"),
        ({"tacho": np.zeros(48_000)}, ValueError, "tachometer"),
        ({"tacho": "pulses"}, TypeError, "real numbers"),
        ({"tacho": np.ones(48_000), "ppr": 0}, ValueError, "ppr"),
        ({"tacho": np.ones(48_000), "ppr": True}, TypeError, "ppr"),
        ({"speed_profile": ([0.0, 0.0], [900.0, 1800.0])}, ValueError, "speed_table"),
        ({"speed_profile": ([0.0, 1.0], [900.0, -5.0])}, ValueError, "speed_rpm"),
        ({"speed_profile": ([0.0, 1.0], [900.0])}, ValueError, "2 times but 1 speeds"),
        ({"speed_profile": 3.0}, TypeError, "speed_profile"),
        ({"speed": "auto", "speed_range": (2000.0, 1000.0)}, ValueError, "max_rpm"),
        ({"speed": "fast"}, TypeError, "rpm"),
        ({"tacho": np.ones(48_000), "samples_per_rev": 2}, ValueError, "samples_per_rev"),
    ],
)
def test_bad_speed_sources(rng, kwargs, exc, match):
    x = rng.standard_normal(48_000)
    with pytest.raises(exc, match=match):
        bd.diagnose(x, FS, GEOMETRY, **kwargs)
