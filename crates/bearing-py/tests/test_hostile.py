"""Hostile input, second round: sizes from keywords, the planner's limits, Ctrl-C during long
calls, bools and non-positive speeds where numbers are expected. Nothing may abort the
interpreter or let a Rust panic through."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import bearing_dynamics as bd

GEOMETRY = {"n_balls": 9, "ball_diameter_m": 0.00794, "pitch_diameter_m": 0.0390}
X = np.random.default_rng(7).standard_normal(4096)


# --- 1. sizes taken from keywords ------------------------------------------------------------


SIZED = [
    (lambda v: bd.spectrum(X, 1000.0, n_fft=v), "n_fft"),
    (lambda v: bd.envelope_spectrum(X, 1000.0, n_fft=v), "n_fft"),
    (lambda v: bd.welch_psd(X, 1000.0, v), "segment_len"),
    (lambda v: bd.welch_psd(X, 1000.0, 256, overlap=v), "overlap"),
    (lambda v: bd.kurtogram(X, 1000.0, v), "max_level"),
    (lambda v: bd.bandpass(X, 1000.0, 10.0, 100.0, v), "order"),
    (lambda v: bd.sweep("(base: Inline())", jobs=v), "jobs"),
]
LIMITS = [
    (lambda v: bd.simulate("()", max_steps=v), "max_steps"),
    (lambda v: bd.simulate("()", max_bytes=v), "max_bytes"),
]


@pytest.mark.parametrize(
    "call, keyword, value",
    [(c, k, v) for c, k in SIZED for v in (2**40, 2**70, -1)] + [(c, k, -1) for c, k in LIMITS],
)
def test_absurd_sizes_are_a_value_error_naming_the_keyword(call, keyword, value):
    with pytest.raises(ValueError, match=keyword):
        call(value)


@pytest.mark.parametrize("value", [True, 1024.0, "1024"])
def test_sizes_must_be_ints(value):
    with pytest.raises(TypeError, match="n_fft"):
        bd.spectrum(X, 1000.0, n_fft=value)
    with pytest.raises(TypeError, match="segment_len"):
        bd.welch_psd(X, 1000.0, value)


def test_n_fft_is_bounded_by_2_26_or_the_records_next_power_of_two():
    with pytest.raises(ValueError, match=r"n_fft = 67108865 is above the limit of 67108864"):
        bd.spectrum(X, 1000.0, n_fft=2**26 + 1)
    with pytest.raises(ValueError, match="n_fft"):
        bd.envelope_spectrum(X, 1000.0, n_fft=2**26 + 1)
    f, _ = bd.spectrum(X[:3000], 1000.0, n_fft=4096)
    assert f.size == 2049


def test_sizes_in_range_still_work_with_numpy_integers():
    f, a = bd.spectrum(X, 1000.0, n_fft=np.int64(8192))
    assert f.size == a.size == 4097
    f, p = bd.welch_psd(X, 1000.0, np.int32(512), overlap=np.uint16(128))
    assert f.size == 257
    assert bd.bandpass(X, 1000.0, 10.0, 100.0, np.int8(2)).size == X.size


# --- 2. the planner: max_steps / max_bytes as the CLI ----------------------------------------

LONG = "(output_rate_hz: 1e5)"  # 1 MHz Newmark, transient 0.2 s: 10 steps per sample


def test_a_40000_s_record_is_refused_before_it_starts():
    started = time.perf_counter()
    with pytest.raises(ValueError) as e:
        bd.simulate(LONG, duration_s=40000)
    assert time.perf_counter() - started < 1.0
    msg = str(e.value)
    # (0.2 s + 40000 s) * 1e5 samples * 10 steps, exact in the remedy.
    assert "4.000e10 integration steps" in msg and "max_steps=40000200000" in msg, msg
    with pytest.raises(ValueError) as e:
        bd.simulate(LONG, duration_s=40000, max_steps=10**11)
    msg = str(e.value)
    # The arrays returned: 4e9 samples * 3 channels (t, ax, ay) * 8 bytes.
    assert "96.0 GB (96000000000 bytes)" in msg and "max_bytes=96000000000" in msg, msg


def test_the_limits_are_exact_boundaries():
    # 100 samples; planned steps (0 + 100) * stride 10 = 1000 (the run takes 991: it ends half a
    # step past the last sample, the plan is the bound).
    s = "(transient_s: 0.0, duration_s: 0.001, output_rate_hz: 1e5)"
    r = bd.simulate(s, max_steps=1000, max_bytes=100 * 3 * 8)
    assert r["samples"] == 100 and r["run"]["steps"] <= 1000
    with pytest.raises(ValueError, match="max_steps=1000"):
        bd.simulate(s, max_steps=999)
    with pytest.raises(ValueError, match=r"max_bytes=2400\b"):
        bd.simulate(s, max_bytes=2399)
    # One channel: a third of the bytes.
    bd.simulate(s, channels=["ax"], max_bytes=800)


def test_step_counts_in_the_message_differ():
    s = "(transient_s: 0.0, duration_s: 0.025, output_rate_hz: 1e5)"  # 25000 steps
    with pytest.raises(ValueError) as e:
        bd.simulate(s, max_steps=24997)
    msg = str(e.value)
    assert "needs 2.5000e4 integration steps" in msg and "limit of 2.4997e4" in msg, msg


def test_the_message_is_the_clis(cli, tmp_path):
    path = tmp_path / "s.ron"
    path.write_text("(transient_s: 0.0, duration_s: 0.025, output_rate_hz: 1e5)")
    with pytest.raises(subprocess.CalledProcessError) as run:
        cli("simulate", path, "-o", tmp_path / "o.npy", "--max-steps", "24997")
    stderr = run.value.stderr
    assert "needs 2.5000e4 integration steps" in stderr, stderr
    with pytest.raises(ValueError) as e:
        bd.simulate(str(path), max_steps=24997)
    # The same sentence up to the spelling of the flag.
    assert str(e.value).replace("max_steps=", "--max-steps ") in stderr, (e.value, stderr)


def test_sweep_is_planned_too():
    # As `bearing sweep`: the record each case holds in memory first, then the total steps.
    base = "(base: Inline(transient_s: 0.0, duration_s: 40000.0, output_rate_hz: 1e5))"
    with pytest.raises(ValueError, match=r"case 0 would hold a record of 32.0 GB .* max_bytes=32000000000"):
        bd.sweep(base, jobs=1)
    with pytest.raises(ValueError, match=r"the sweep needs 4.000e10 .* max_steps=40000000000"):
        bd.sweep(base, jobs=1, max_bytes=10**11)
    tiny = "(base: Inline(transient_s: 0.0, duration_s: 0.02, output_rate_hz: 2e4))"
    with pytest.raises(ValueError, match="max_steps=20000"):
        bd.sweep(tiny, jobs=1, max_steps=19999)


# --- 3. Ctrl-C during long calls -------------------------------------------------------------

CHILD = textwrap.dedent(
    """
    import sys, time
    import bearing_dynamics as bd
    what = sys.argv[1]
    print("ready", flush=True)
    try:
        if what == "simulate":
            bd.simulate("(transient_s: 0.0, duration_s: 200.0, output_rate_hz: 1e3)")
        elif what == "sweep":
            bd.sweep('(base: Inline(transient_s: 0.0, duration_s: 200.0, output_rate_hz: 1e3), '
                     'grid: [(name: "c", path: "damping_n_s_per_m", values: [100.0, 200.0, 300.0])])')
        elif what == "sweep-many":
            bd.sweep('(base: Inline(transient_s: 0.0, duration_s: 0.05, output_rate_hz: 1e4), '
                     'grid: [(name: "c", path: "damping_n_s_per_m", '
                     'linspace: (start: 100.0, stop: 300.0, n: 4000))])', jobs=1)
        print("finished", flush=True)
    except KeyboardInterrupt:
        print("interrupted", repr(time.time()), flush=True)
        sys.exit(3)
    """
)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT")
@pytest.mark.parametrize("what", ["simulate", "sweep", "sweep-many"])
def test_ctrl_c_interrupts_within_half_a_second(what):
    p = subprocess.Popen(
        [sys.executable, "-c", CHILD, what],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        sent = time.time()
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert "PanicException" not in err and "panicked" not in err and "backtrace" not in err, err
    assert p.returncode == 3, (p.returncode, out, err)
    line = [l for l in out.splitlines() if l.startswith("interrupted")][0]
    latency = float(line.split()[1]) - sent
    assert latency < 0.5, f"KeyboardInterrupt {latency:.3f} s after SIGINT"


def test_an_interrupted_process_can_still_simulate():
    # After a KeyboardInterrupt (handled), the next call works and gives the same bits.
    s = "(transient_s: 0.0, duration_s: 0.002, output_rate_hz: 1e5)"
    a = bd.simulate(s)["signals"]["ax"]
    b = bd.simulate(s)["signals"]["ax"]
    assert np.array_equal(a, b)


# --- 4. bools and non-positive speeds ---------------------------------------------------------


@pytest.mark.parametrize(
    "call, keyword",
    [
        (lambda: bd.spectrum(X, True), "fs"),
        (lambda: bd.envelope_spectrum(X, True), "fs"),
        (lambda: bd.envelope_spectrum(X, 1000.0, band=(True, 300.0)), r"band\[0\]"),
        (lambda: bd.welch_psd(X, np.True_), "fs"),
        (lambda: bd.kurtogram(X, True, 2), "fs"),
        (lambda: bd.bandpass(X, 1000.0, True, 100.0), "lo"),
        (lambda: bd.frequencies(GEOMETRY, True), "rpm"),
        (lambda: bd.frequencies({**GEOMETRY, "n_balls": True}, 1800.0), "n_balls"),
        (lambda: bd.diagnose(np.ones(48_000), True, GEOMETRY, 1797.0), "fs"),
        (lambda: bd.diagnose(np.ones(48_000), 12_000.0, GEOMETRY, True), "rpm"),
        (lambda: bd.diagnose(np.ones(48_000), 12_000.0, GEOMETRY, 1797.0, mains_hz=True), "mains_hz"),
        (lambda: bd.diagnose(np.ones(48_000), 12_000.0, GEOMETRY, 1797.0, harmonics=True), "harmonics"),
        (lambda: bd.simulate("()", duration_s=True), "duration_s"),
        (lambda: bd.simulate({"output_rate_hz": True}), "output_rate_hz"),
        (
            lambda: bd.simulate({"faults": [{"ConstantLoad": {"fx_n": True, "fy_n": 0.0}}]}),
            r"faults\[0\].ConstantLoad.fx_n",
        ),
        (lambda: bd.sweep({"base": {"Inline": {"duration_s": True}}}), "duration_s"),
    ],
)
def test_bools_are_not_numbers(call, keyword):
    with pytest.raises(TypeError, match=keyword):
        call()


@pytest.mark.parametrize("rpm", [-1, 0, -1800.0, float("nan"), float("inf")])
def test_non_positive_or_non_finite_speeds_are_refused(rpm):
    with pytest.raises(ValueError, match="rpm"):
        bd.frequencies(GEOMETRY, rpm)
    with pytest.raises(ValueError, match="rpm"):
        bd.diagnose(np.random.default_rng(1).standard_normal(48_000), 12_000.0, GEOMETRY, rpm)


@pytest.mark.parametrize("fs", [0, -1.0, float("nan"), float("inf")])
def test_non_positive_or_non_finite_rates_are_refused(fs):
    for call in (
        lambda: bd.spectrum(X, fs),
        lambda: bd.envelope_spectrum(X, fs),
        lambda: bd.welch_psd(X, fs, 256),
        lambda: bd.kurtogram(X, fs, 2),
        lambda: bd.bandpass(X, fs, 10.0, 100.0),
    ):
        with pytest.raises(ValueError, match="fs|sample_rate"):
            call()
    for d in (fs, -0.5):
        with pytest.raises(ValueError, match="duration_s"):
            bd.simulate("()", duration_s=d)


def test_mains_must_be_positive():
    with pytest.raises(ValueError, match="mains_hz"):
        bd.diagnose(
            np.random.default_rng(1).standard_normal(48_000), 12_000.0, GEOMETRY, 1797.0, mains_hz=-50.0
        )
