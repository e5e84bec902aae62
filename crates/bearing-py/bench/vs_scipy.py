"""One process, one-shot and warm calls of bearing_dynamics against scipy (not a test: timings
depend on the host). Needs scipy:

    python crates/bearing-py/bench/vs_scipy.py [n]        # n samples, default 4_000_000
    python crates/bearing-py/bench/vs_scipy.py [n] --interleaved   # alternating, min of 9

For each function it prints the wall time of the first call in the process (one-shot: FFT plans
not yet cached), the median of warm calls, the time of the Rust core inside the call
(`_core._last_core_seconds()`, so call / core - 1 is the Python overhead), and the median of the
scipy equivalent:

- envelope_spectrum (band 2-5 kHz, squared, Hann) vs scipy: sosfiltfilt-free FFT band-pass is what
  we do, so the scipy equivalent is the textbook chain `hilbert(x)` then `rfft(|z|^2 * hann)`
  (no band-pass: scipy's side does less work);
- spectrum (Hann, amplitude-scaled) vs `rfft(x * hann)`;
- welch_psd(4096) vs `scipy.signal.welch(x, fs, nperseg=4096)`;
- bandpass (Butterworth order 4, zero phase) vs `sosfiltfilt(butter(4, band, output="sos"), x)`.
"""

import sys
import time

import numpy as np
import scipy.fft
import scipy.signal

import bearing_dynamics as bd
from bearing_dynamics import _core

FS = 12_000.0
WARM = 7


def timed(fn):
    t0 = time.perf_counter()
    r = fn()
    return time.perf_counter() - t0, r


def bench(label, ours, theirs):
    first, _ = timed(ours)
    first_core = _core._last_core_seconds()
    warm, core = [], []
    for _ in range(WARM):
        t, r = timed(ours)
        warm.append(t)
        core.append(_core._last_core_seconds())
        del r
    ref = [timed(theirs)[0] for _ in range(WARM)]
    w, c, s = np.median(warm), np.median(core), np.median(ref)
    print(
        f"{label:20s} one-shot {first * 1e3:8.1f} ms (core {first_core * 1e3:8.1f})  warm {w * 1e3:8.1f} ms"
        f"  core {c * 1e3:8.1f} ms  overhead {100 * (w / c - 1):5.1f} %  scipy {s * 1e3:8.1f} ms"
        f"  speed-up {s / w:5.2f}x"
    )


def interleaved(label, ours, theirs, runs=9):
    """Ours and scipy's alternating call by call (both see the same load), min of `runs` each."""
    ours(), theirs()
    a, b = [], []
    for _ in range(runs):
        a.append(timed(ours)[0])
        b.append(timed(theirs)[0])
    print(f"{label:20s} interleaved min {min(a) * 1e3:8.1f} ms  scipy {min(b) * 1e3:8.1f} ms  speed-up {min(b) / min(a):5.2f}x")


def main():
    args = [a for a in sys.argv[1:] if a != "--interleaved"]
    if "--interleaved" in sys.argv[1:]:
        global bench
        bench = interleaved
    n = int(float(args[0])) if args else 4_000_000
    x = np.random.default_rng(1).standard_normal(n)
    win = scipy.signal.get_window("hann", n)
    print(f"n = {n}, fs = {FS} Hz, bearing_dynamics {bd.__version__}, scipy {scipy.__version__}, numpy {np.__version__}")

    def scipy_envelope():
        z = scipy.signal.hilbert(x)
        return np.abs(scipy.fft.rfft((np.abs(z) ** 2) * win))

    bench("envelope_spectrum", lambda: bd.envelope_spectrum(x, FS, (2000.0, 5000.0), True), scipy_envelope)
    bench("spectrum", lambda: bd.spectrum(x, FS), lambda: np.abs(scipy.fft.rfft(x * win)))
    bench("welch_psd", lambda: bd.welch_psd(x, FS, 4096), lambda: scipy.signal.welch(x, FS, nperseg=4096))
    sos = scipy.signal.butter(4, (2000.0, 5000.0), btype="bandpass", fs=FS, output="sos")
    bench("bandpass", lambda: bd.bandpass(x, FS, 2000.0, 5000.0, order=4), lambda: scipy.signal.sosfiltfilt(sos, x))


if __name__ == "__main__":
    main()
