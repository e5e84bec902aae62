"""sweep(): the table of `bearing sweep` (results.csv) bit for bit, statistics against numpy of
each case simulated on its own, thread-count independence, bad definitions, the GIL."""

import csv
import io

import numpy as np
import pytest

import bearing_dynamics as bd
from conftest import SCENARIOS, ticks_during

# A 2 x 2 grid over a cage-friction + out-of-balance case: 20 ms records at 20 kHz after a 2 ms
# transient, so that a debug build runs each case in a fraction of a second.
BASE = """Inline(name: "tiny", faults: [CageFriction(balls: [2, 4], stiffness_change: 0.1),
          OutOfBalance(amplitude_n: 50.0)], transient_s: 0.002, duration_s: 0.02,
          output_rate_hz: 20000.0)"""
GRID = """[
        (name: "f_ce_n", path: "faults.1.amplitude_n", values: [1.0, 100.0]),
        (name: "xi", path: "faults.0.stiffness_change", linspace: (start: -0.1, stop: 0.1, n: 2)),
    ]"""
DEF = f"(\n    base: {BASE},\n    grid: {GRID},\n    analysis: (carriers: [1, 2]),\n)\n"
PARAMS = [(1.0, -0.1), (1.0, 0.1), (100.0, -0.1), (100.0, 0.1)]


def case_scenario(f_ce, xi, duration_s=0.02):
    """Case (f_ce, xi) of DEF written out as a scenario dict, independently of the grid code."""
    return {
        "name": "tiny",
        "faults": [
            {"CageFriction": {"balls": [2, 4], "stiffness_change": xi}},
            {"OutOfBalance": {"amplitude_n": f_ce}},
        ],
        "transient_s": 0.002,
        "duration_s": duration_s,
        "output_rate_hz": 20000.0,
    }


@pytest.fixture(scope="module")
def table():
    return bd.sweep(DEF, jobs=2)


def test_columns_are_those_of_results_csv_in_order(table):
    assert list(table)[:9] == ["case", "f_ce_n", "xi", "rms", "peak", "kurtosis", "A_fc", "A_fb", "A_2fb"]
    assert "R_L_fb" in table and "R_U_2fb" in table and list(table)[-1] == "estimator"
    assert table["case"].dtype == np.int64 and list(table["case"]) == [0, 1, 2, 3]
    # Grid order: the first axis varies slowest; linspace hits both ends exactly.
    np.testing.assert_array_equal(table["f_ce_n"], [1.0, 1.0, 100.0, 100.0])
    np.testing.assert_array_equal(table["xi"], [-0.1, 0.1, -0.1, 0.1])
    assert table["rms"].dtype == np.float64 and table["lines_resolved"].dtype == np.bool_
    assert list(table["estimator"]) == ["least-squares(Hann-weighted)"] * 4
    assert all(isinstance(v, np.ndarray) and len(v) == 4 for v in table.values())


def test_bit_identical_to_the_cli_results_csv(cli, tmp_path, table):
    path = tmp_path / "sweep.ron"
    path.write_text(DEF)
    cli("sweep", path, "-o", tmp_path / "out")
    with open(tmp_path / "out" / "results.csv", newline="") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]
    assert header == list(table)
    for k, name in enumerate(header):
        cells = [r[k] for r in rows]
        got = table[name]
        if got.dtype == np.bool_:
            assert [c == "true" for c in cells] == list(got), name
            assert set(cells) <= {"true", "false"}
        elif got.dtype.kind == "U":
            assert cells == list(got), name
        else:
            # The CLI writes each float in its shortest round-trip form: parsing it gives the bits.
            np.testing.assert_array_equal(got, np.array([float(c) for c in cells]), err_msg=name)


def test_statistics_equal_numpy_of_each_case_simulated_alone(table):
    for i, (f_ce, xi) in enumerate(PARAMS):
        ax = bd.simulate(case_scenario(f_ce, xi), channels=["ax"])["signals"]["ax"]
        assert len(ax) == 400
        assert table["rms"][i] == pytest.approx(np.sqrt(np.mean(ax**2)), rel=1e-12)
        assert table["peak"][i] == np.abs(ax).max()
        d = ax - ax.mean()
        assert table["kurtosis"][i] == pytest.approx(np.mean(d**4) / np.mean(d**2) ** 2, rel=1e-10)
    # A 100 N out-of-balance force shakes the race far more than 1 N (model.md §8).
    assert table["rms"][2] > 5 * table["rms"][0]


def test_same_table_for_any_jobs_and_any_form_of_the_definition(table, tmp_path):
    path = tmp_path / "sweep.ron"
    path.write_text(DEF)
    as_dict = {
        "base": {"Inline": case_scenario(50.0, 0.1)},
        "grid": [
            {"name": "f_ce_n", "path": "faults.1.amplitude_n", "values": [1.0, 100.0]},
            {"name": "xi", "path": "faults.0.stiffness_change", "linspace": {"start": -0.1, "stop": 0.1, "n": 2}},
        ],
        "analysis": {"carriers": [1, 2]},
    }
    for other in (bd.sweep(DEF, jobs=1), bd.sweep(DEF), bd.sweep(path, jobs=3), bd.sweep(str(path)), bd.sweep(as_dict)):
        assert list(other) == list(table)
        for name in table:
            np.testing.assert_array_equal(other[name], table[name], err_msg=name)


def test_a_base_file_is_relative_to_the_sweep_file(tmp_path):
    (tmp_path / "base.ron").write_text("(" + BASE[len("Inline(") :])
    path = tmp_path / "sweep.ron"
    path.write_text('(base: File("base.ron"), grid: [(name: "m", path: "mass_kg", values: [0.5, 0.6])])')
    t = bd.sweep(path, jobs=1)
    np.testing.assert_array_equal(t["m"], [0.5, 0.6])
    assert np.all(np.isfinite(t["rms"]))


@pytest.mark.parametrize(
    "definition, kwargs, match",
    [
        ("(base: Inline(name: \"x\"), grid: [(name: 1)])", {}, "line 1"),
        ("(base: Inline(name: \"x\"), colour: 3)", {}, "colour"),
        (DEF.replace("faults.0.stiffness_change", "faults.7.stiffness_change"), {}, 'grid parameter "xi"'),
        (DEF.replace('name: "xi"', 'name: "rms"'), {}, "result column"),
        (DEF.replace("n: 2)", "n: 0)"), {}, "n >= 1"),
        (DEF.replace("linspace: (start: -0.1", "linspace: (start: -1.5"), {}, r"case 0 \(f_ce_n=1, xi=-1.5\) is invalid"),
        (DEF.replace("analysis: (carriers", 'analysis: (channel: "zz", carriers'), {}, r"case 0 .*zz"),
        (DEF.replace("carriers: [1, 2]", "carriers: [0]"), {}, "carriers"),
        ('(base: File("/no/such/base.ron"))', {}, "base scenario"),
        ("missing-sweep.ron", {}, "neither an existing file"),
        ({"base": {"Inline": {"mass_kg": "heavy"}}}, {}, "mass_kg"),
        (DEF, {"jobs": 0}, "jobs must be at least 1"),
        (DEF, {"jobs": -2}, "jobs must be at least 1"),
    ],
)
def test_bad_definitions_are_value_errors_before_anything_runs(definition, kwargs, match):
    with pytest.raises(ValueError, match=match):
        bd.sweep(definition, **kwargs)


def test_a_failed_simulation_is_a_runtime_error_naming_the_case():
    # An RK45 allowed 50 steps cannot integrate 22 ms of the stiff contact model.
    bad = DEF.replace("output_rate_hz: 20000.0)", "output_rate_hz: 20000.0, integrator: Rk45(max_steps: 50))")
    with pytest.raises(RuntimeError, match=r"case 0 \(f_ce_n=1, xi=-0.1\): simulation failed: .*maximum number of steps"):
        bd.sweep(bad, jobs=1)


def test_python_threads_run_while_sweeping():
    # With the GIL held, the counting thread could not advance during the call.
    long = DEF.replace("duration_s: 0.02", "duration_s: 0.75")
    _, during, elapsed = ticks_during(lambda: bd.sweep(long, jobs=1))
    core = bd._core._last_core_seconds()
    assert core > 0.05
    assert during >= 5, (during, elapsed)


# Labelled records (`records: true`) of fixtures/scenarios/lab_spall_12k.ron: a healthy case (a
# defect of depth 0) and an outer-race spall, 0.1 s of RK45 output at 48 kHz measured at 12 kHz
# with noise at 10 dB.
LABELLED = """(
    base: File("%s"),
    grid: [(name: "depth_m", path: "faults.1.depth_m", values: [0.0, 1e-5])],
    records: true,
)""" % (SCENARIOS / "lab_spall_12k.ron")


def test_records_are_the_labelled_set_bearing_sweep_writes(cli, tmp_path):
    mine = tmp_path / "py-records"
    t = bd.sweep(LABELLED, jobs=2, records_dir=mine)
    np.testing.assert_array_equal(t["depth_m"], [0.0, 1e-5])
    manifest = (mine / "manifest.ron").read_text()
    assert manifest.count("id: \"case-") == 2
    assert "fault: Healthy" in manifest and "fault: OuterRace" in manifest
    assert manifest.count("snr_db: 10.0") == 2
    for i in range(2):
        x = np.load(mine / f"case-{i:06d}.npy")
        assert x.dtype == np.float64 and x.shape == (1200,) and np.all(np.isfinite(x))
        assert "samples: 1200" in manifest
    # The same bytes as the command line's OUT/records, and the same table.
    path = tmp_path / "lab.ron"
    path.write_text(LABELLED)
    out = tmp_path / "out"
    cli("sweep", path, "-o", out, "--jobs", "1")
    for name in ["manifest.ron", "case-000000.npy", "case-000001.npy"]:
        assert (mine / name).read_bytes() == (out / "records" / name).read_bytes(), name
    rows = list(csv.DictReader(io.StringIO((out / "results.csv").read_text())))
    np.testing.assert_array_equal(t["rms"], [float(r["rms"]) for r in rows])
    # A definition with `output` puts them in OUTPUT/records, relative to the sweep file.
    path.write_text(LABELLED.replace("records: true", 'records: true, output: "o2"'))
    bd.sweep(path, jobs=1)
    assert (tmp_path / "o2" / "records" / "manifest.ron").read_bytes() == (mine / "manifest.ron").read_bytes()


def test_records_need_the_flag_and_a_directory():
    with pytest.raises(ValueError, match="records: .*no directory"):
        bd.sweep(LABELLED, jobs=1)
    with pytest.raises(ValueError, match="add `records: true`"):
        bd.sweep(DEF, jobs=1, records_dir="never-written")
    with pytest.raises(ValueError, match="`records` must be true or false"):
        bd.sweep(LABELLED.replace("records: true", "records: 2"), jobs=1, records_dir="never-written")
