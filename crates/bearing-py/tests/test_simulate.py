"""simulate(): against the CLI (bit-identical), the equations of motion, and bad scenarios."""

import os
import threading
import time

import numpy as np
import pytest

import bearing_dynamics as bd
from conftest import SCENARIOS, SHORT_RON, ticks_during


def test_default_channels_and_metadata():
    r = bd.simulate(SHORT_RON)
    assert list(r["signals"]) == ["t", "ax", "ay"]
    assert [c["name"] for c in r["channels"]] == ["t", "ax", "ay"]
    assert r["channels"][1]["unit"] == "m/s^2"
    assert r["samples"] == 2000 and r["sample_rate_hz"] == 1e5
    t = r["signals"]["t"]
    assert t.dtype == np.float64 and t.shape == (2000,)
    np.testing.assert_allclose(t, np.arange(2000) * 1e-5, rtol=0, atol=1e-15)
    assert r["record_start_s"] == t[0] and r["record_end_s"] == pytest.approx(t[-1], abs=1e-15)
    # The sidecar's frequencies are the kinematic ones of the scenario's bearing and speed.
    f = bd.frequencies(r["scenario"]["geometry"], 3600.0, rotating="outer")
    for k in ("cage", "ball_spin", "bpfo", "bpfi", "varying_compliance"):
        assert r["frequencies_hz"][k] == f[k + "_hz"]
    # Newmark at dt = 1 µs up to the last sample, (2000 − 1) · 10 steps and a partial one.
    assert r["run"]["integrator"] == "Newmark" and r["run"]["steps"] == 19_991
    assert 0 < r["run"]["wall_time_s"]
    assert r["scenario"]["name"] == "short" and r["scenario"]["duration_s"] == 0.02


def test_bit_identical_to_the_cli(cli, tmp_path):
    scen = tmp_path / "short.ron"
    scen.write_text(SHORT_RON)
    out = tmp_path / "out.npy"
    cli("simulate", scen, "-o", out, "--channels", "t,x,vy,ax,q3")
    table = np.load(out)
    r = bd.simulate(scen, channels=["t", "x", "vy", "ax", "q3"])
    for i, name in enumerate(["t", "x", "vy", "ax", "q3"]):
        np.testing.assert_array_equal(r["signals"][name], table[:, i], err_msg=name)


def test_cli_overrides_match(cli, tmp_path):
    out = tmp_path / "o.npy"
    path = SCENARIOS / "healthy.ron"
    cli("simulate", path, "-o", out, "--duration", "0.001", "--integrator", "rk45")
    r = bd.simulate(str(path), duration_s=0.001, integrator="rk45")
    assert r["run"]["integrator"] == "Rk45"
    table = np.load(out)
    for i, name in enumerate(["t", "ax", "ay"]):
        np.testing.assert_array_equal(r["signals"][name], table[:, i], err_msg=name)


def test_equations_of_motion_hold_on_every_sample():
    # m ẍ + c ẋ − Σ Q_j cos θ_j = m g + F_x and m ÿ + c ẏ − Σ Q_j sin θ_j = F_y (model.md §2),
    # θ_j = 2π (j−1)/N + ω_c t + θ_0, evaluated here in numpy from the returned channels.
    names = ["t", "vx", "vy", "ax", "ay"] + [f"q{j}" for j in range(1, 10)]
    r = bd.simulate(SHORT_RON, channels=names)
    s = r["signals"]
    q = np.stack([s[f"q{j}"] for j in range(1, 10)])
    theta = (
        2 * np.pi * np.arange(9)[:, None] / 9
        + 2 * np.pi * r["frequencies_hz"]["cage"] * s["t"][None, :]
        + r["theta0_rad"]
    )
    m, c, g = 0.5, 200.0, 9.81
    rx = m * s["ax"] + c * s["vx"] - (q * np.cos(theta)).sum(0) - (m * g + 20.0)
    ry = m * s["ay"] + c * s["vy"] - (q * np.sin(theta)).sum(0) - 5.0
    assert q.max() > 1.0  # the balls carry the load
    assert np.abs(rx).max() < 1e-6 * m * g and np.abs(ry).max() < 1e-6 * m * g


def test_dict_ron_text_and_file_agree():
    text = (SCENARIOS / "healthy.ron").read_text()
    a = bd.simulate(text, duration_s=0.001)
    b = bd.simulate(SCENARIOS / "healthy.ron", duration_s=0.001)
    d = bd.simulate(b["scenario"], duration_s=0.001)
    for k in ("t", "ax", "ay"):
        np.testing.assert_array_equal(a["signals"][k], b["signals"][k])
        np.testing.assert_array_equal(a["signals"][k], d["signals"][k])
    minimal = bd.simulate(
        {
            "transient_s": 0.0,
            "duration_s": 0.001,
            "output_rate_hz": 1e5,
            "integrator": {"Rk45": {}},
            "faults": [{"ConstantLoad": {"fx_n": 20.0, "fy_n": 5.0}}],
        }
    )
    assert minimal["run"]["integrator"] == "Rk45" and minimal["samples"] == 100


@pytest.mark.parametrize(
    "scenario, kwargs, match",
    [
        ("(mass_kg: -1.0)", {}, "mass_kg"),
        ("(colour: 3)", {}, "unknown field `colour`"),
        ("(mass_kg: 0.5", {}, "line 1"),
        ({"mass_kg": "heavy"}, {}, "^mass_kg: .*real number"),
        ({"faults": [{"CageFriction": {"balls": "two"}}]}, {}, r"^faults\[0\]\.CageFriction\.balls"),
        ({"geometry": {"n_balls": 2}}, {}, "ball_diameter_m|n_balls"),
        (SHORT_RON, {"duration_s": -1.0}, "duration_s"),
        (SHORT_RON, {"duration_s": float("nan")}, "duration_s"),
        (SHORT_RON, {"integrator": "euler"}, "newmark"),
        (SHORT_RON, {"channels": ["zz"]}, "unknown channel"),
        (SHORT_RON, {"channels": ["q10"]}, "q1..q9"),
        (SHORT_RON, {"channels": ["ax", "ax"]}, "twice"),
        (SHORT_RON, {"channels": []}, "no channels"),
        ("missing.ron", {}, "neither an existing file"),
    ],
)
def test_bad_scenarios_are_value_errors(scenario, kwargs, match):
    with pytest.raises(ValueError, match=match):
        bd.simulate(scenario, **kwargs)


# Long enough that a call takes well over 50 ms on a fast machine (1 s took 49 ms on one).
LONG_RON = SHORT_RON.replace("duration_s: 0.02", "duration_s: 3.0")


def test_python_threads_run_while_simulating():
    # With the GIL held, the counting thread could not advance during the call.
    r, during, elapsed = ticks_during(lambda: bd.simulate(LONG_RON))
    assert r["run"]["wall_time_s"] > 0.05
    # Held GIL: no tick during the call (one at most, at the hand-over).
    assert during >= 5, (during, elapsed)


@pytest.mark.skipif((os.cpu_count() or 1) < 2, reason="needs two cores")
def test_two_threads_simulate_in_parallel():
    # Two runs one after the other against the same two runs in two threads, measured back to
    # back. GIL held: ratio = parallel / (serial / 2) ≈ 2 (the threads take turns); released on
    # two cores: ≈ 1. The machine may be shared: up to five attempts, the first below 1.6
    # passes; if none is and the serial runs did not even get one whole core (process CPU time /
    # wall time), the host is too busy to tell and the test is skipped, naming the numbers.
    def run():
        bd.simulate(LONG_RON)

    run()  # warm up
    attempts = []
    for _ in range(5):
        t0, c0 = time.perf_counter(), time.process_time()
        run()
        run()
        serial, serial_cpu = time.perf_counter() - t0, time.process_time() - c0
        threads = [threading.Thread(target=run) for _ in range(2)]
        t0 = time.perf_counter()
        for th in threads:
            th.start()
        for th in threads:
            th.join()
        parallel = time.perf_counter() - t0
        attempts.append((parallel / (serial / 2), serial_cpu / serial))
        if attempts[-1][0] < 1.6:
            return
    if max(share for _, share in attempts) < 0.9:
        pytest.skip(f"host too busy to measure: (ratio, CPU share of one core) = {attempts}")
    pytest.fail(f"two threads did not run in parallel: (ratio, CPU share) = {attempts}")
