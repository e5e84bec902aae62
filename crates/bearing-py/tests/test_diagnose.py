"""diagnose(): verdicts on synthetic records and the committed CWRU excerpts, the JSON contract,
the CLI's `bearing diagnose --format json` where it exists, and bad inputs."""

import json
import math
import subprocess

import numpy as np
import pytest

import bearing_dynamics as bd
from conftest import DATA, ROOT

GEOMETRY = DATA / "cwru_6205.ron"
EXCERPTS = ROOT / "fixtures" / "recordings"
CONTRACT = {"fault", "status", "fundamental_hz", "measured_hz", "harmonics", "snr_db",
            "false_alarm_probability", "reason"}


def outer_race_record(rng, fs=12_000.0, rpm=1797.0, seconds=4.0):
    """A 3 kHz resonance struck at BPFO (each impact 0.5 % early or late, as slipping balls do),
    plus noise: the synthetic record of bearing-diagnosis' doc example, in numpy."""
    bpfo = bd.frequencies(GEOMETRY, rpm)["bpfo_hz"]
    n = int(seconds * fs)
    x = 0.3 * (rng.random(n) - 0.5)
    t = np.arange(int(0.008 * fs)) / fs
    ring = np.exp(-t * 800.0) * np.sin(2 * np.pi * 3000.0 * t)
    for k in range(int(seconds * bpfo)):
        i = int(np.ceil((k + 0.01 * (rng.random() - 0.5)) / bpfo * fs))
        m = min(len(ring), n - i)
        if m > 0:
            x[i : i + m] += ring[:m]
    return x


def statuses(d):
    return {v["fault"]: v["status"] for v in d["verdicts"]}


def test_outer_race_fault_is_found_and_nothing_else(rng):
    x = outer_race_record(rng)
    d = bd.diagnose(x, 12_000.0, GEOMETRY, 1797.0)
    s = statuses(d)
    assert s["outer_race"] == "present", d["verdicts"]
    assert [f for f, st in s.items() if st == "present"] == ["outer_race"]
    assert set(s) == {"outer_race", "inner_race", "ball", "cage"}
    v = next(v for v in d["verdicts"] if v["fault"] == "outer_race")
    assert CONTRACT <= set(v)
    assert v["measured_hz"] == pytest.approx(v["fundamental_hz"], rel=0.01)
    assert v["false_alarm_probability"] < 1e-4
    assert {"verdicts", "band", "statistics", "record", "frequencies", "options", "severity"} <= set(d)
    assert d["record"]["samples"] == len(x) and d["record"]["sample_rate_hz"] == 12_000.0
    assert d["frequencies"]["bpfo_hz"] == bd.frequencies(GEOMETRY, 1797.0)["bpfo_hz"]
    # Scaling the record changes no verdict (the test is scale-free).
    assert statuses(bd.diagnose(1e3 * x, 12_000.0, GEOMETRY, 1797.0)) == s


def test_shaft_harmonics_and_noise_are_never_a_fault(rng):
    fs, rpm = 12_000.0, 1797.0
    t = np.arange(int(4 * fs)) / fs
    x = rng.standard_normal(len(t))
    for h in range(1, 11):
        x += 0.5 / h * np.cos(2 * np.pi * h * rpm / 60 * t + h)
    d = bd.diagnose(x, fs, GEOMETRY, rpm)
    assert "present" not in statuses(d).values(), d["verdicts"]


@pytest.mark.parametrize(
    "name, rpm, fault",
    [
        ("cwru_130_or007_12k_de", 1796.0, "outer_race"),
        ("cwru_105_ir007_12k_de", 1797.0, "inner_race"),
        ("cwru_97_normal_48k_de", 1796.0, None),
    ],
)
def test_committed_cwru_excerpts(name, rpm, fault):
    x = np.load(EXCERPTS / f"{name}.npy")
    fs = 48_000.0 if "48k" in name else 12_000.0
    present = [f for f, s in statuses(bd.diagnose(x, fs, GEOMETRY, rpm)).items() if s == "present"]
    assert present == ([fault] if fault else []), present


def test_a_roughly_known_speed_is_refined_as_the_cli_does(cli):
    # The inner-race excerpt given 2.5 % slow (a nameplate speed) with a tolerance of 4 %: the
    # speed is refined from its shaft lines and the inner race is present, as at 1797 rpm.
    rec = EXCERPTS / "cwru_105_ir007_12k_de.npy"
    d = bd.diagnose(np.load(rec), 12_000.0, GEOMETRY, 1752.0, speed_tolerance=0.04)
    e = d["speed_estimate"]
    assert e["refined"] and abs(e["rpm"] - 1797.0) <= e["uncertainty_rpm"] + 3.0, e
    assert statuses(d)["inner_race"] == "present"
    assert "speed_estimate" not in bd.diagnose(np.load(rec), 12_000.0, GEOMETRY, 1797.0)
    report = cli.json("diagnose", rec, "--fs", "12000", "--bearing", GEOMETRY, "--speed", "1752",
                      "--speed-tolerance", "0.04")
    assert same(json.loads(json.dumps(d)), report) or same(d, report), (d, report)


def test_options_and_the_spectrum(rng):
    x = outer_race_record(rng)
    d = bd.diagnose(x, 12_000.0, GEOMETRY, 1797.0, band=(2000.0, 4000.0), prewhiten="none",
                    harmonics=4, return_spectrum=True)
    assert d["band"]["low_hz"] == 2000.0 and d["band"]["high_hz"] == 4000.0
    assert d["options"]["prewhiten"] == "none" and d["options"]["harmonics"] == 4
    f, a = d["envelope_spectrum"]["frequencies_hz"], d["envelope_spectrum"]["amplitude"]
    assert f.shape == a.shape and f[1] == pytest.approx(d["record"]["bin_hz"])
    bpfo = d["frequencies"]["bpfo_hz"]
    window = (f > 0.9 * bpfo) & (f < 1.1 * bpfo)
    assert f[window][a[window].argmax()] == pytest.approx(bpfo, rel=0.01)


def same(a, b):
    """Equality of decoded JSON and the dict, NaN/None and float round trip aside."""
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return isinstance(b, (list, tuple)) and len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, float) and math.isnan(a):
        return b is None or (isinstance(b, float) and math.isnan(b))
    return a == b


def test_same_fields_and_numbers_as_the_cli(cli, tmp_path):
    try:
        cli("diagnose", "--help")
    except subprocess.CalledProcessError:
        pytest.skip("this bearing CLI has no diagnose subcommand yet")
    rec = EXCERPTS / "cwru_105_ir007_12k_de.npy"
    report = cli.json("diagnose", rec, "--fs", "12000", "--bearing", GEOMETRY, "--speed", "1797")
    d = bd.diagnose(np.load(rec), 12_000.0, GEOMETRY, 1797.0)
    assert same(json.loads(json.dumps(d)), report) or same(d, report), (d, report)


@pytest.mark.parametrize(
    "x, kwargs, exc, match",
    [
        (np.full(4096, np.nan), {}, ValueError, "not finite"),
        (np.ones(100), {}, ValueError, "at least"),
        (np.ones((4096, 2)), {}, ValueError, "1-D"),
        (np.ones(4096, dtype=complex), {}, TypeError, "real numbers"),
        (None, {"fs": 0.0}, ValueError, "fs_hz"),
        (None, {"fs": -12_000.0}, ValueError, "fs_hz"),
        (None, {"rpm": 0.0}, ValueError, "speed_rpm"),
        (None, {"rpm": float("nan")}, ValueError, "speed_rpm"),
        (None, {"colour": "red"}, ValueError, "unknown field `colour`"),
        (None, {"band": (5000.0, 7000.0)}, ValueError, "band"),
        (None, {"band": (3000.0, 3010.0)}, ValueError, "band"),
        (None, {"prewhiten": "wavelet"}, ValueError, "prewhiten|unknown variant"),
    ],
)
def test_bad_input(rng, x, kwargs, exc, match):
    if x is None:
        x = rng.standard_normal(48_000)
    args = {"fs": 12_000.0, "rpm": 1797.0}
    for k in ("fs", "rpm"):
        if k in kwargs:
            args[k] = kwargs.pop(k)
    with pytest.raises(exc, match=match):
        bd.diagnose(x, args["fs"], GEOMETRY, args["rpm"], **kwargs)
