"""Spectra, envelope, Welch, kurtogram and band-pass against independent numpy computations."""

import tracemalloc

import numpy as np
import pytest

import bearing_dynamics as bd

FS = 10_000.0


def tone(f, a=1.0, n=10_000, fs=FS, phase=0.3):
    t = np.arange(n) / fs
    return a * np.cos(2 * np.pi * f * t + phase)


@pytest.mark.parametrize("window", ["hann", "rectangular", "flattop"])
def test_pure_tone_amplitude(window):
    # 1 s record: 1 Hz bins, the tone sits on bin 1234.
    f, a = bd.spectrum(tone(1234.0, 2.5), FS, window=window)
    assert len(f) == len(a) == 5001
    assert f[1234] == 1234.0
    assert a[1234] == pytest.approx(2.5, rel=1e-9)
    assert a.argmax() == 1234


def test_spectrum_equals_a_numpy_rfft(rng):
    x = rng.standard_normal(4096) + 0.5
    f, a = bd.spectrum(x, FS, n_fft=8192, remove_mean=True)
    n = len(x)
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(n) / n)  # periodic Hann
    spec = np.abs(np.fft.rfft((x - x.mean()) * w, 8192)) / w.sum()
    spec[1:-1] *= 2
    np.testing.assert_allclose(a, spec, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(f, np.fft.rfftfreq(8192, 1 / FS), rtol=1e-15)


def test_envelope_of_an_am_signal():
    t = np.arange(10_000) / FS
    x = (1 + 0.3 * np.cos(2 * np.pi * 50 * t)) * np.cos(2 * np.pi * 2000 * t)
    f, a = bd.envelope_spectrum(x, FS)
    assert f[a.argmax()] == 50.0 and a.max() == pytest.approx(0.3, abs=1e-9)
    f, a = bd.envelope_spectrum(x, FS, band=(1500.0, 2500.0), squared=True)
    # |z|² = (1 + m cos)²: 2m at f_m, m²/2 at 2 f_m.
    assert a[50] == pytest.approx(0.6, abs=1e-9)
    assert a[100] == pytest.approx(0.045, abs=1e-9)


def test_welch_parseval_and_numpy_reference(rng):
    x = rng.standard_normal(8192) * 3.0
    # Rectangular segments tiling the record, no detrending: sum(P) df is exactly mean(x²).
    f, p = bd.welch_psd(x, FS, 512, overlap=0, window="rectangular", detrend=False)
    assert p.sum() * (f[1] - f[0]) == pytest.approx(np.mean(x**2), rel=1e-12)
    # Hann, 50 % overlap, mean removed: a naive numpy Welch.
    f, p = bd.welch_psd(x, FS, 512)
    m, step = 512, 256
    w = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(m) / m)
    segs = [x[i : i + m] for i in range(0, len(x) - m + 1, step)]
    acc = sum(np.abs(np.fft.rfft((s - s.mean()) * w)) ** 2 for s in segs)
    ref = acc / (FS * (w**2).sum() * len(segs))
    ref[1:-1] *= 2
    np.testing.assert_allclose(p, ref, rtol=1e-10)


def butterworth_gain(f, lo, hi, order, fs):
    """|H|² of the forward-backward band-pass: 1/(1 + ((Ω² − Ω0²)/(B Ω))^(2N)) (bearing-signal's
    filter module docs, Oppenheim & Schafer §7.1-7.2), written out here."""
    om = lambda v: 2 * fs * np.tan(np.pi * v / fs)  # noqa: E731
    w1, w2, w = om(lo), om(hi), om(f)
    return 1 / (1 + ((w * w - w1 * w2) / ((w2 - w1) * w)) ** (2 * order))


@pytest.mark.parametrize("f0", [400.0, 1000.0, 1414.0, 2000.0, 2600.0])
def test_bandpass_gain(f0):
    lo, hi, order = 1000.0, 2000.0, 4
    n = 20_000
    y = bd.bandpass(tone(f0, n=n), FS, lo, hi, order)
    mid = slice(n // 4, 3 * n // 4)  # away from the edge transients
    t = np.arange(n)[mid] / FS
    basis = np.stack([np.cos(2 * np.pi * f0 * t), np.sin(2 * np.pi * f0 * t)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, y[mid], rcond=None)
    gain = np.hypot(*coef)
    assert gain == pytest.approx(butterworth_gain(f0, lo, hi, order, FS), rel=2e-3, abs=1e-6)


def test_kurtogram_structure_and_level_zero(rng):
    n = 2**14
    x = rng.standard_normal(n)
    # Bursts of a 3 kHz resonance every 10 ms: impulsive, high kurtosis near 3 kHz.
    t = np.arange(400) / FS
    burst = 8 * np.exp(-t * 800) * np.sin(2 * np.pi * 3000 * t)
    for start in range(0, n - 400, 100):
        x[start : start + 400] += burst
    k = bd.kurtogram(x, FS, 5)
    np.testing.assert_allclose(k["levels"], [0, 1, np.log2(3), 2, 1 + np.log2(3), 3,
                                             2 + np.log2(3), 4, 3 + np.log2(3), 5])
    assert k["matrix"].shape == (10, 3 * 2**5)
    assert [len(r) for r in k["kurtosis"]][:4] == [1, 2, 3, 4]
    # Level 0 is the real signal's excess kurtosis m4/m2² − 3.
    c = x - x.mean()
    assert k["kurtosis"][0][0] == pytest.approx(np.mean(c**4) / np.mean(c**2) ** 2 - 3, rel=1e-9)
    best = k["best"]
    assert best["low_hz"] <= 3000.0 <= best["high_hz"]
    assert best["kurtosis"] == pytest.approx(k["matrix"].max())
    assert best["high_hz"] - best["low_hz"] == pytest.approx(best["bandwidth_hz"])


def test_other_dtypes_lists_and_strided_views_are_converted():
    x = np.round(tone(700.0, 100.0)).astype(np.int32)
    ref = bd.spectrum(x.astype(np.float64), FS)[1]
    np.testing.assert_array_equal(bd.spectrum(x, FS)[1], ref)
    np.testing.assert_array_equal(bd.spectrum(x.tolist(), FS)[1], ref)
    wide = np.repeat(x.astype(np.float64), 2)
    np.testing.assert_array_equal(bd.spectrum(wide[::2], FS)[1], ref)
    ro = x.astype(np.float64)
    ro.flags.writeable = False
    np.testing.assert_array_equal(bd.spectrum(ro, FS)[1], ref)


def peak_traced_bytes(fn):
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_float64_contiguous_input_is_not_copied(rng):
    # numpy reports its allocations to tracemalloc; the library's own buffers are Rust's.
    x = rng.standard_normal(1_000_000)  # 8 MB
    x32 = x.astype(np.float32)
    bd.envelope_spectrum(x[:4096], FS)  # warm up
    in_place = peak_traced_bytes(lambda: bd.envelope_spectrum(x, FS))
    converted = peak_traced_bytes(lambda: bd.envelope_spectrum(x32, FS))
    assert in_place < 1_000_000, in_place
    assert converted >= 8_000_000, converted


BAD_X = [
    (np.array([1.0, np.nan, 2.0] * 100), ValueError, "not finite"),
    (np.array([1.0, np.inf] * 200), ValueError, "not finite"),
    (np.zeros((100, 2)), ValueError, "1-D"),
    (np.array(3.0), ValueError, "1-D"),
    (np.array([], dtype=float), ValueError, "elements"),
    (np.ones(300, dtype=complex), TypeError, "real numbers"),
    (np.array(["a"] * 300), TypeError, "real numbers"),
]


@pytest.mark.parametrize("x, exc, match", BAD_X)
@pytest.mark.parametrize(
    "call",
    [
        lambda x, fs: bd.spectrum(x, fs),
        lambda x, fs: bd.envelope_spectrum(x, fs),
        lambda x, fs: bd.welch_psd(x, fs, 16),
        lambda x, fs: bd.kurtogram(x, fs, 1),
        lambda x, fs: bd.bandpass(x, fs, 100.0, 200.0),
    ],
)
def test_bad_signal(call, x, exc, match):
    with pytest.raises(exc, match=match):
        call(x, FS)


@pytest.mark.parametrize("fs", [0.0, -1.0, float("nan"), float("inf")])
@pytest.mark.parametrize(
    "call",
    [
        lambda x, fs: bd.spectrum(x, fs),
        lambda x, fs: bd.envelope_spectrum(x, fs),
        lambda x, fs: bd.welch_psd(x, fs, 16),
        lambda x, fs: bd.kurtogram(x, fs, 1),
        lambda x, fs: bd.bandpass(x, fs, 100.0, 200.0),
    ],
)
def test_bad_sample_rate(call, fs):
    with pytest.raises(ValueError, match="sample_rate_hz"):
        call(np.ones(1024), fs)


def test_bad_options():
    x = tone(100.0)
    with pytest.raises(ValueError, match="band.high_hz"):
        bd.envelope_spectrum(x, FS, band=(100.0, 6000.0))
    with pytest.raises(ValueError, match="band.high_hz"):
        bd.envelope_spectrum(x, FS, band=(300.0, 200.0))
    with pytest.raises(ValueError, match="window"):
        bd.spectrum(x, FS, window="kaiser")
    with pytest.raises(ValueError, match="n_fft"):
        bd.spectrum(x, FS, n_fft=10)
    with pytest.raises(ValueError, match="overlap"):
        bd.welch_psd(x, FS, 64, overlap=64)
    with pytest.raises(ValueError, match="max_level"):
        bd.kurtogram(x, FS, 20)
    with pytest.raises(ValueError, match="order"):
        bd.bandpass(x, FS, 100.0, 200.0, 0)
