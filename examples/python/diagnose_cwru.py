"""Load a CWRU record, pick a demodulation band, and look at the squared envelope spectrum
with the fault bands marked.

    pip install ./crates/bearing-py            # once
    python examples/python/diagnose_cwru.py    # the outer-race record, 0.007 in, 12 kHz
    python examples/python/diagnose_cwru.py ../shared/data/bearing-recordings/cwru_105_ir007_12k_de.npy \
        --fs 12000 --rpm 1797 --plot ir.png

With matplotlib installed, the spectrum is plotted (to --plot FILE, else on screen);
otherwise the script prints the table only. The geometry is the SKF 6205 of the CWRU drive end.
"""

import argparse
import pathlib

import numpy as np

import bearing_dynamics as bd

ROOT = pathlib.Path(__file__).resolve().parents[2]
RECORDS = ROOT.parent / "shared" / "data" / "bearing-recordings"
GEOMETRY = ROOT / "crates" / "bearing-cli" / "tests" / "data" / "cwru_6205.ron"
SLIP = 0.02  # fault lines sit up to ~2 % from their kinematic value


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("record", nargs="?", default=RECORDS / "cwru_130_or007_12k_de.npy")
    p.add_argument("--fs", type=float, default=12_000.0, help="sample rate, Hz")
    p.add_argument("--rpm", type=float, default=1796.0, help="shaft speed (inner race), rpm")
    p.add_argument("--geometry", default=GEOMETRY, help="GEOMETRY.ron of the bearing")
    p.add_argument("--plot", help="write the figure to this file instead of showing it")
    a = p.parse_args()

    x = np.load(a.record)
    f = bd.frequencies(str(a.geometry), a.rpm, rotating="inner")
    # The band: the kurtogram's best band, level 0 (the whole band) excluded.
    k = bd.kurtogram(x, a.fs, 5, min_level=1.0, exclude_lowest_band=True)
    band = (k["best"]["low_hz"], k["best"]["high_hz"])
    freqs, amp = bd.envelope_spectrum(x, a.fs, band=band, squared=True)

    print(f"{pathlib.Path(a.record).name}: {len(x)} samples at {a.fs:g} Hz, shaft {a.rpm:g} rpm")
    print(f"band {band[0]:.0f}-{band[1]:.0f} Hz (kurtogram level {k['best']['level']:.2f}, "
          f"kurtosis {k['best']['kurtosis']:.1f})\n")
    print(f"{'line':6} {'nominal Hz':>10} {'peak Hz':>9} {'peak/median':>11}")
    lines = {"BPFO": f["bpfo_hz"], "BPFI": f["bpfi_hz"], "BSF": f["ball_spin_twice_hz"],
             "FTF": f["cage_hz"], "shaft": f["reference_hz"]}
    for name, hz in lines.items():
        inside = (freqs >= hz * (1 - SLIP)) & (freqs <= hz * (1 + SLIP))
        near = (freqs >= 0.5 * hz) & (freqs <= 1.5 * hz)
        i = np.flatnonzero(inside)[np.argmax(amp[inside])]
        print(f"{name:6} {hz:10.2f} {freqs[i]:9.2f} {amp[i] / np.median(amp[near]):11.1f}")

    try:
        import matplotlib

        if a.plot:
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("\n(matplotlib is not installed: no plot)")
        return
    fig, ax = plt.subplots(figsize=(10, 4))
    shown = freqs <= 6 * f["bpfi_hz"]
    ax.plot(freqs[shown], amp[shown], lw=0.8, color="k")
    colours = {"BPFO": "tab:red", "BPFI": "tab:blue", "BSF": "tab:green"}
    for name, colour in colours.items():
        for h in range(1, 6):
            c = h * lines[name]
            ax.axvspan(c * (1 - SLIP), c * (1 + SLIP), color=colour, alpha=0.2,
                       label=name if h == 1 else None)
    ax.set_xlabel("frequency, Hz")
    ax.set_ylabel("squared envelope spectrum, g²")
    ax.set_title(f"{pathlib.Path(a.record).name}, band {band[0]:.0f}-{band[1]:.0f} Hz")
    ax.legend()
    fig.tight_layout()
    if a.plot:
        fig.savefig(a.plot, dpi=120)
        print(f"\nwrote {a.plot}")
    else:
        plt.show()


if __name__ == "__main__":
    main()
