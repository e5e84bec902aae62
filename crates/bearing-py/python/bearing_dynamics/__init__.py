"""Rolling-bearing vibration simulation and fault diagnosis from numpy.

Every function calls the Rust library crates of the bearing-dynamics workspace (the same code as
the ``bearing`` command line); this package has no numerics of its own.

- :func:`simulate` runs a scenario (RON text, a path, or a dict) and returns numpy arrays per
  channel plus the run's metadata;
- :func:`frequencies` gives a bearing's kinematic characteristic frequencies;
- :func:`spectrum`, :func:`envelope_spectrum`, :func:`welch_psd`, :func:`kurtogram` and
  :func:`bandpass` analyse a signal;
- :func:`diagnose` gives a verdict per fault type (present / absent / inconclusive) with the
  evidence, the same fields as ``bearing diagnose --format json``; at a constant speed
  (``rpm``), or through a changing one in the order domain: a tachometer channel
  (``tacho=``, ``ppr=``), a speed profile (``speed_profile=`` a path or ``(t, rpm)`` arrays) or
  ``speed="auto"`` (tracked from the record);
- :func:`severity` gives the ISO 20816-3 (ISO 10816-3) vibration severity of a record, and
  :func:`trend` trends a machine's records over its life with a baseline and alarms
  (bearing-monitor, as ``bearing severity`` and ``bearing trend``);
- :func:`sweep` runs a parameter grid over a scenario (a SWEEP.ron definition) and returns the
  table of ``bearing sweep`` as a dict of numpy arrays, one per column.

Input arrays that are float64, 1-D and C-contiguous are read in place (no copy); others are
converted with ``numpy.ascontiguousarray(x, dtype=numpy.float64)``. The GIL is released while
the Rust code works, so threads run in parallel. Bad input raises ``ValueError`` (or
``TypeError`` for a non-real dtype), a failed computation ``RuntimeError``, each with the
library's message.
"""

from ._core import (
    __version__,
    bandpass,
    diagnose,
    envelope_spectrum,
    frequencies,
    kurtogram,
    severity,
    simulate,
    spectrum,
    sweep,
    trend,
    welch_psd,
)

__all__ = [
    "__version__",
    "bandpass",
    "diagnose",
    "envelope_spectrum",
    "frequencies",
    "kurtogram",
    "severity",
    "simulate",
    "spectrum",
    "sweep",
    "trend",
    "welch_psd",
]
