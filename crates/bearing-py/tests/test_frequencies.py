"""frequencies(): against the kinematic formulas in numpy, CWRU's published multipliers and the CLI."""

import numpy as np
import pytest

import bearing_dynamics as bd
from conftest import DATA

CWRU = {
    "name": "SKF 6205",
    "n_balls": 9,
    "ball_diameter_m": 7.940040e-3,
    "pitch_diameter_m": 3.903980e-2,
}


def kinematic(n, db, d, alpha_deg, fi, fo):
    """Harris & Kotzalas ch. 8, written out independently of the library."""
    g = db / d * np.cos(np.radians(alpha_deg))
    fc = 0.5 * (fi * (1 - g) + fo * (1 + g))
    return {
        "cage_hz": abs(fc),
        "ball_spin_hz": d / (2 * db) * (1 - g * g) * abs(fo - fi),
        "bpfo_hz": n * abs(fc - fo),
        "bpfi_hz": n * abs(fc - fi),
        "varying_compliance_hz": n * abs(fc),
    }


@pytest.mark.parametrize("rotating", ["inner", "outer"])
@pytest.mark.parametrize("rpm", [600.0, 1797.0, 3600.0])
def test_formulas(rotating, rpm):
    g = dict(CWRU, contact_angle_deg=12.0)
    f = bd.frequencies(g, rpm, rotating)
    hz = rpm / 60
    fi, fo = (hz, 0.0) if rotating == "inner" else (0.0, hz)
    want = kinematic(9, 7.940040e-3, 3.903980e-2, 12.0, fi, fo)
    for k, v in want.items():
        assert f[k] == pytest.approx(v, rel=1e-13), k
    assert f["ball_spin_twice_hz"] == pytest.approx(2 * want["ball_spin_hz"], rel=1e-13)
    assert f["reference_hz"] == pytest.approx(hz, rel=1e-15)
    assert f["multiples"]["bpfi"] == pytest.approx(want["bpfi_hz"] / hz, rel=1e-13)
    assert f["speed_rpm"] == rpm and f["rotating"] == rotating
    assert f["bearing"]["name"] == "SKF 6205"


def test_cwru_published_multipliers():
    # CWRU Bearing Data Center: BPFI 5.4152, BPFO 3.5848, FTF 0.39828, BSF 4.7135 (x shaft),
    # 4 significant digits: relative error below 1e-4 (FTF deviates most, +7.1e-5).
    m = bd.frequencies(CWRU, 1797.0)["multiples"]
    assert m["bpfi"] == pytest.approx(5.4152, rel=1e-4)
    assert m["bpfo"] == pytest.approx(3.5848, rel=1e-4)
    assert m["cage"] == pytest.approx(0.39828, rel=1e-4)
    assert m["ball_spin_twice"] == pytest.approx(4.7135, rel=1e-4)


def test_paper_bearing_outer_race():
    # The paper's MB-ER-16K, outer race at 3600 rpm (bearing-kinematics' doc example).
    f = bd.frequencies(DATA / "paper_mb_er_16k.ron", 3600.0, rotating="outer")
    assert f["cage_hz"] == pytest.approx(36.058, abs=1e-3)
    assert f["ball_spin_hz"] == pytest.approx(142.506, abs=1e-3)
    assert f["varying_compliance_hz"] == pytest.approx(324.52, abs=1e-2)


def test_same_numbers_as_the_cli(cli):
    path = DATA / "cwru_6205.ron"
    report = cli.json("freqs", path, "--speed", "1797")
    f = bd.frequencies(str(path), 1797.0)
    names = {
        "BPFO": "bpfo_hz",
        "BPFI": "bpfi_hz",
        "FTF": "cage_hz",
        "BSF1": "ball_spin_hz",
        "BSF2": "ball_spin_twice_hz",
        "FVC": "varying_compliance_hz",
    }
    assert len(report["lines"]) == len(names)
    for line in report["lines"]:
        assert f[names[line["name"]]] == line["hz"], line["name"]
    assert f["reference_hz"] == report["reference_hz"]
    assert f["bearing"]["name"] == report["bearing"]["name"]


def test_ron_text_and_dict_agree():
    text = open(DATA / "cwru_6205.ron").read()
    a = bd.frequencies(text, 1797.0)
    b = bd.frequencies(CWRU, 1797.0)
    assert a["bpfo_hz"] == b["bpfo_hz"]


@pytest.mark.parametrize(
    "geometry, match",
    [
        (dict(CWRU, n_balls=2), "n_balls"),
        (dict(CWRU, ball_diameter_m=0.05), "ball_diameter_m"),
        (dict(CWRU, contact_angle_deg=95.0), "contact_angle_deg"),
        (dict(CWRU, colour="red"), "colour"),
        ({"n_balls": 9}, "ball_diameter_m"),
        ("(n_balls: 9, ball_diameter_m: ", "line 1"),
        ("no/such/file.ron", "neither an existing file"),
    ],
)
def test_bad_geometry_is_a_value_error(geometry, match):
    with pytest.raises(ValueError, match=match):
        bd.frequencies(geometry, 1797.0)


def test_bad_speed_and_race():
    with pytest.raises(ValueError, match="speed_rpm"):
        bd.frequencies(CWRU, float("nan"))
    with pytest.raises(ValueError, match="inner"):
        bd.frequencies(CWRU, 1797.0, rotating="sideways")
