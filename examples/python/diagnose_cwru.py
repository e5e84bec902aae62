"""Diagnose a CWRU record and plot its squared envelope spectrum with the fault bands marked.

    pip install ./crates/bearing-py            # once
    python examples/python/diagnose_cwru.py    # the outer-race excerpt, 0.007 in, 12 kHz
    python examples/python/diagnose_cwru.py ../shared/data/bearing-recordings/cwru_105_ir007_12k_de.npy \
        --fs 12000 --rpm 1797 --plot ir.png

Prints one line per fault type (verdict, line found, SNR, why). With matplotlib installed, the
spectrum is plotted (to --plot FILE, else on screen); without it, the table is all. The geometry
is the SKF 6205 of the CWRU drive end; the record defaults to the committed 2 s excerpt.
"""

import argparse
import pathlib

import numpy as np

import bearing_dynamics as bd

ROOT = pathlib.Path(__file__).resolve().parents[2]
RECORD = ROOT / "fixtures" / "recordings" / "cwru_130_or007_12k_de.npy"
GEOMETRY = ROOT / "crates" / "bearing-cli" / "tests" / "data" / "cwru_6205.ron"
COLOURS = {"outer_race": "tab:red", "inner_race": "tab:blue", "ball": "tab:green", "cage": "tab:purple"}


def table(d):
    print(f"band {d['band']['low_hz']:.0f}-{d['band']['high_hz']:.0f} Hz: {d['band']['reason']}\n")
    print(f"{'fault':11} {'verdict':13} {'nominal Hz':>10} {'found Hz':>9} {'SNR dB':>7}  why")
    for v in d["verdicts"]:
        found = f"{v['measured_hz']:9.2f}" if v["measured_hz"] is not None else f"{'-':>9}"
        snr = f"{v['snr_db']:7.1f}" if v["snr_db"] is not None else f"{'-':>7}"
        print(f"{v['fault']:11} {v['status']:13} {v['fundamental_hz']:10.2f} {found} {snr}  {v['reason']}")


def plot(d, title, path):
    try:
        import matplotlib

        if path:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("\n(matplotlib is not installed: no plot)")
        return
    f = d["envelope_spectrum"]["frequencies_hz"]
    a = d["envelope_spectrum"]["amplitude"]
    fig, ax = plt.subplots(figsize=(10, 4))
    shown = f <= 4 * d["frequencies"]["bpfi_hz"]
    ax.plot(f[shown], a[shown], lw=0.8, color="k")
    for v in d["verdicts"]:
        for i, h in enumerate(v["harmonics"]):
            lo, hi = h["band_hz"]
            ax.axvspan(lo, hi, color=COLOURS[v["fault"]], alpha=0.25,
                       label=f"{v['fault']} ({v['status']})" if i == 0 else None)
    ax.set_xlabel("frequency, Hz")
    ax.set_ylabel("squared envelope spectrum, g²")
    ax.set_title(title)
    ax.legend()
    fig.tight_layout()
    if path:
        fig.savefig(path, dpi=120)
        print(f"\nwrote {path}")
    else:
        plt.show()


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("record", nargs="?", default=RECORD, help="1-D float64 .npy record")
    p.add_argument("--fs", type=float, default=12_000.0, help="sample rate, Hz")
    p.add_argument("--rpm", type=float, default=1796.0, help="shaft speed (inner race), rpm")
    p.add_argument("--geometry", default=GEOMETRY, help="GEOMETRY.ron of the bearing")
    p.add_argument("--plot", help="write the figure to this file instead of showing it")
    a = p.parse_args()

    x = np.load(a.record)
    d = bd.diagnose(x, a.fs, str(a.geometry), a.rpm, rotating="inner", return_spectrum=True)
    name = pathlib.Path(a.record).name
    print(f"{name}: {len(x)} samples at {a.fs:g} Hz, shaft {a.rpm:g} rpm")
    table(d)
    plot(d, f"{name}: squared envelope spectrum, {d['band']['low_hz']:.0f}-{d['band']['high_hz']:.0f} Hz", a.plot)


if __name__ == "__main__":
    main()
