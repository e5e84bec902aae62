"""Shared fixtures: the repository root, the `bearing` command line, small scenarios."""

import json
import os
import pathlib
import subprocess
import threading
import time

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]
DATA = ROOT / "crates" / "bearing-cli" / "tests" / "data"
SCENARIOS = ROOT / "fixtures" / "scenarios"

# A short healthy-bearing case under an extra constant load (Table 1 defaults otherwise):
# 20 ms at 100 kHz, no transient, so that a debug-built CLI runs it in well under a second.
SHORT_RON = """(
    name: "short",
    faults: [ConstantLoad(fx_n: 20.0, fy_n: 5.0)],
    transient_s: 0.0,
    duration_s: 0.02,
    output_rate_hz: 1e5,
)"""


def ticks_during(call):
    """Runs `call()` while a Python thread ticks every millisecond; returns (its result, the
    number of ticks during the call, the call's wall time in s). With the GIL held the ticking
    thread cannot advance, so a call that releases it shows ticks."""
    done = threading.Event()
    ticks = []

    def count():
        while not done.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    th = threading.Thread(target=count)
    th.start()
    time.sleep(0.01)
    start = time.perf_counter()
    result = call()
    end = time.perf_counter()
    done.set()
    th.join()
    return result, sum(1 for t in ticks if start < t < end), end - start


def _cli_path():
    env = os.environ.get("BEARING_CLI")
    if env:
        return pathlib.Path(env)
    built = [ROOT / "target" / p / "bearing" for p in ("debug", "release")]
    built = [p for p in built if p.is_file()]
    return max(built, key=lambda p: p.stat().st_mtime) if built else None


@pytest.fixture(scope="session")
def cli():
    """Runs `bearing ARGS...` and returns its stdout. Skips when the binary is not built, unless
    BEARING_REQUIRE_CLI=1 (set by .ci/python-test), where a missing binary fails."""
    path = _cli_path()
    if path is None or not path.is_file():
        if os.environ.get("BEARING_REQUIRE_CLI") == "1":
            pytest.fail(f"the bearing CLI is required but not found ({path})")
        pytest.skip("the bearing CLI is not built (cargo build -p bearing-cli)")

    def run(*args):
        out = subprocess.run(
            [str(path), "-q", *map(str, args)], check=True, capture_output=True, text=True
        )
        return out.stdout

    run.json = lambda *args: json.loads(run(*args, "--format", "json"))
    return run


@pytest.fixture()
def rng():
    return np.random.default_rng(20221108)
