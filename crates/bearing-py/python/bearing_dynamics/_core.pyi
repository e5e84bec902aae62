"""Type stubs of the extension module ``bearing_dynamics._core`` (docstrings live in the module)."""

import os
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

__version__: str

FloatArray = npt.NDArray[np.float64]
ArrayLike = npt.ArrayLike
Window = Literal["hann", "rectangular", "flattop"]
GeometryArg = Union[Mapping[str, Any], str, "os.PathLike[str]"]
ScenarioArg = Union[Mapping[str, Any], str, "os.PathLike[str]"]
SweepArg = Union[Mapping[str, Any], str, "os.PathLike[str]"]

class ChannelInfo(TypedDict):
    name: str
    unit: str
    description: str

class SidecarFrequencies(TypedDict):
    cage: float
    ball_spin: float
    ball_spin_twice: float
    bpfo: float
    bpfi: float
    varying_compliance: float

class RunInfo(TypedDict):
    integrator: Literal["Newmark", "Rk45"]
    steps: int
    rejected_steps: int
    newton_iterations: int
    max_newton_iterations: int
    evaluations: int
    breakpoints: int
    equilibrium_iterations: int
    equilibrium_residual_n: float
    wall_time_s: float

class SimulationResult(TypedDict):
    signals: Dict[str, FloatArray]
    sample_rate_hz: float
    samples: int
    record_start_s: float
    record_end_s: float
    channels: List[ChannelInfo]
    frequencies_hz: SidecarFrequencies
    run: RunInfo
    initial_x_m: Tuple[float, float]
    theta0_rad: float
    versions: Dict[str, str]
    scenario: Dict[str, Any]

class Multiples(TypedDict):
    cage: float
    ball_spin: float
    ball_spin_twice: float
    bpfo: float
    bpfi: float
    varying_compliance: float

class Frequencies(TypedDict):
    cage_hz: float
    ball_spin_hz: float
    ball_spin_twice_hz: float
    bpfo_hz: float
    bpfi_hz: float
    varying_compliance_hz: float
    reference_hz: float
    multiples: Multiples
    speed_rpm: float
    rotating: str
    bearing: Dict[str, Any]

class KurtogramBand(TypedDict):
    level: float
    row: int
    band_index: int
    centre_hz: float
    bandwidth_hz: float
    kurtosis: float
    low_hz: float
    high_hz: float

class KurtogramResult(TypedDict):
    sample_rate_hz: float
    levels: FloatArray
    kurtosis: List[FloatArray]
    matrix: npt.NDArray[np.float64]
    best: KurtogramBand

def simulate(
    scenario: ScenarioArg,
    *,
    duration_s: Optional[float] = None,
    integrator: Optional[Literal["newmark", "rk45"]] = None,
    channels: Optional[Sequence[str]] = None,
    # The CLI's limits (--max-steps, --max-bytes) and defaults; max_bytes counts the returned
    # arrays in memory (samples x channels x 8).
    max_steps: int = 10_000_000_000,
    max_bytes: int = 8_000_000_000,
) -> SimulationResult: ...
def frequencies(
    geometry: GeometryArg, rpm: float, rotating: Literal["inner", "outer"] = "inner"
) -> Frequencies: ...
def spectrum(
    x: ArrayLike,
    fs: float,
    *,
    window: Window = "hann",
    n_fft: Optional[int] = None,
    remove_mean: bool = False,
) -> Tuple[FloatArray, FloatArray]: ...
def envelope_spectrum(
    x: ArrayLike,
    fs: float,
    band: Optional[Tuple[float, float]] = None,
    squared: bool = False,
    window: Window = "hann",
    *,
    n_fft: Optional[int] = None,
) -> Tuple[FloatArray, FloatArray]: ...
def welch_psd(
    x: ArrayLike,
    fs: float,
    segment_len: int = 1024,
    *,
    overlap: Optional[int] = None,
    window: Window = "hann",
    detrend: bool = True,
) -> Tuple[FloatArray, FloatArray]: ...
def kurtogram(
    x: ArrayLike,
    fs: float,
    max_level: int,
    *,
    min_level: float = 0.0,
    exclude_lowest_band: bool = False,
) -> KurtogramResult: ...
def bandpass(x: ArrayLike, fs: float, lo: float, hi: float, order: int = 4) -> FloatArray: ...
def diagnose(
    x: ArrayLike,
    fs: float,
    geometry: GeometryArg,
    rpm: Optional[float] = None,
    *,
    speed: Union[float, Literal["auto"], None] = None,
    tacho: Optional[ArrayLike] = None,
    ppr: int = 1,
    tacho_level: Optional[float] = None,
    speed_profile: Union[str, "os.PathLike[str]", Tuple[ArrayLike, ArrayLike], None] = None,
    speed_range: Tuple[float, float] = (60.0, 6000.0),
    track_order: float = 1.0,
    samples_per_rev: Optional[int] = None,
    rotating: Literal["inner", "outer"] = "inner",
    mains_hz: Optional[float] = None,
    return_spectrum: bool = False,
    units: Optional[Literal["g", "m/s^2", "mm/s", "m/s"]] = None,
    machine_group: Literal[1, 2] = 2,
    support: Literal["rigid", "flexible"] = "rigid",
    prewhiten: Literal["cepstrum", "none"] = ...,
    band: Union[Literal["kurtogram"], Tuple[float, float], Mapping[str, Any]] = ...,
    envelope: Literal["squared", "plain"] = ...,
    harmonics: int = ...,
    sidebands: int = ...,
    slip: float = ...,
    slip_consistency: float = ...,
    min_band_multiple: float = ...,
    kurtogram_max_level: int = ...,
    line_false_alarm: float = ...,
    fault_false_alarm: float = ...,
    min_harmonics: int = ...,
    band_search: bool = ...,
    band_support: bool = ...,
    raw_envelope: bool = ...,
    speed_tolerance: float = ...,
) -> Dict[str, Any]: ...
def sweep(
    definition: SweepArg,
    *,
    jobs: Optional[int] = None,
    # As `bearing sweep`: total steps of all cases; the record one case holds in memory.
    max_steps: int = 10_000_000_000,
    max_bytes: int = 8_000_000_000,
    # With `records: true` in the definition: where the labelled records + manifest.ron go.
    records_dir: Optional[Union[str, os.PathLike[str]]] = None,
) -> Dict[str, npt.NDArray[Any]]: ...
def _last_core_seconds() -> float: ...


def severity(
    x: ArrayLike,
    fs: float,
    units: Literal["g", "m/s^2", "mm/s", "m/s"],
    rpm: float,
    *,
    machine_group: Literal[1, 2] = 2,
    support: Literal["rigid", "flexible"] = "rigid",
) -> Dict[str, Any]:
    """ISO 20816-3 (ISO 10816-3) severity: velocity RMS in 10-1000 Hz (2-1000 Hz below
    600 rpm) in mm/s and its zone A-D (ISO 10816-3:2009 Tables A.1, A.2)."""
    ...

def trend(
    source: Union[str, "os.PathLike[str]"],
    *,
    geometry: Optional[GeometryArg] = None,
    rpm: Optional[float] = None,
    rotating: Literal["inner", "outer"] = "inner",
    fs: Optional[float] = None,
    units: Optional[Literal["g", "m/s^2", "mm/s", "m/s"]] = None,
    column: Optional[int] = None,
    baseline: int = 20,
    baseline_span: Optional[Tuple[int, int]] = None,
    persistence: int = 2,
    false_alarm: float = 0.01,
    design_records: int = 1000,
    machine_group: Literal[1, 2] = 2,
    support: Literal["rigid", "flexible"] = "rigid",
    output: Optional[Union[str, "os.PathLike[str]"]] = None,
) -> Dict[str, Any]:
    """A machine's records over its life, as `bearing trend`: per record the indicators,
    severity, verdicts and alarms; the baseline thresholds; first alarm and first fault."""
    ...
