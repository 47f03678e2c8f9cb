"""`crankcheck cosim` on a single FMU against `fmpy.simulate_fmu`.

Both masters are driven by the same input signals (a CSV file for crankcheck, the same numbers as
a structured array for fmpy) and must give the same samples:

* rows: fmpy records the outputs at t0 after initialization and after every `fmi2DoStep`; the
  master does the same (row t_{n+1} = outputs after `fmi2DoStep(t_n, h)` with the inputs of t_n
  still set), so there is *no* one-step shift between the two;
* time grid: both use t_n = t0 + n*h and pass t_{n+1} - t_n as the step;
* inputs: both interpolate continuous Real inputs linearly (the same formula) and hold Integer and
  Boolean inputs, so the FMU sees bit-identical inputs and the outputs agree exactly.

Run from the repository root: `.venv/bin/python -m pytest tests/test_cosim_fmpy.py`.
The FMUs come from `cargo xtask fmus` (`$CARGO_TARGET_DIR/fmus` or `target/fmus`; a missing one
fails the test), the `crankcheck` binary from `cargo build` (run by the fixture).
"""

import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv

from conftest import ROOT, drive_and_coast_signal, packaged_fmu, target_dir


def fmu_path(name: str) -> Path:
    return packaged_fmu(name)


@pytest.fixture(scope="module")
def crankcheck() -> Path:
    """The debug `crankcheck` binary, built (or found up to date) by cargo right here, so the
    tests never run a stale binary."""
    build = subprocess.run(
        ["cargo", "build", "--quiet", "--bin", "crankcheck"], cwd=ROOT, capture_output=True, text=True
    )
    if build.returncode != 0:
        pytest.fail(f"building crankcheck failed:\n{build.stderr}")
    exe = target_dir() / "debug" / "crankcheck"
    assert exe.is_file()
    return exe


def dvm_inputs(t: np.ndarray) -> np.ndarray:
    """Deterministic 3rd-gear signals: a torque ramp with a 2 Hz ripple, rising speeds."""
    engine = 150.0 + 20.0 * t + 3.0 * np.sin(2 * np.pi * 2.0 * t)  # rad/s
    ratio = 1.950
    output = engine / ratio
    wheel = 3.075 * 1.950 * (200.0 + 30.0 * t) * 0.95 + 15.0 * np.sin(2 * np.pi * 5.0 * t)
    signals = np.zeros(
        len(t),
        dtype=[
            ("time", np.float64),
            ("wheelTorqueLeft", np.float64),
            ("wheelTorqueRight", np.float64),
            ("engineSpeed", np.float64),
            ("turbineSpeed", np.float64),
            ("gearboxOutputSpeed", np.float64),
            ("oilTemperature", np.float64),
            ("referenceTorque", np.float64),
            ("gear", np.int32),
            ("lockupClosed", np.bool_),
        ],
    )
    signals["time"] = t
    signals["wheelTorqueLeft"] = wheel / 2
    signals["wheelTorqueRight"] = -wheel / 2  # right sensor mounted inverted
    signals["engineSpeed"] = engine
    signals["turbineSpeed"] = engine
    signals["gearboxOutputSpeed"] = output
    signals["oilTemperature"] = 353.15
    signals["referenceTorque"] = 200.0 + 30.0 * t
    signals["gear"] = np.where(t < 0.5, 2, 3)  # a held Integer step inside the run
    signals["lockupClosed"] = t >= 0.25
    return signals


def write_input_csv(path: Path, signals: np.ndarray) -> None:
    names = signals.dtype.names
    with open(path, "w") as f:
        f.write(",".join(names) + "\n")
        for row in signals:
            f.write(",".join(repr(int(v)) if isinstance(v, (np.integer, np.bool_)) else repr(float(v)) for v in row) + "\n")


def run_cosim(exe: Path, fmu: Path, out: Path, *extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(exe), "cosim", str(fmu), "--output", str(out), "--quiet", *extra],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )


def ramp_signal(stop: float, h: float) -> np.ndarray:
    # Input samples at half the communication step, so linear interpolation is exercised.
    return dvm_inputs(np.round(np.arange(0.0, stop + 1e-9, h / 2), 10))


def noisy_open_converter_signal(stop: float, h: float) -> np.ndarray:
    # A pull and coast-down with sensor noise and an open (slipping) converter, sampled at h.
    return drive_and_coast_signal(h=h, duration=stop, seed=3, lockup=False)


@pytest.mark.parametrize("make_signal", [ramp_signal, noisy_open_converter_signal])
def test_dvm_single_fmu_matches_fmpy_sample_for_sample(crankcheck, tmp_path, make_signal):
    fmu = fmu_path("CrankshaftTorqueDVM")
    md = read_model_description(str(fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert "crankshaftTorque" in outputs

    h, stop = 0.01, 2.0
    signals = make_signal(stop, h)
    input_csv = tmp_path / "in.csv"
    write_input_csv(input_csv, signals)

    reference = simulate_fmu(
        str(fmu),
        start_time=0.0,
        stop_time=stop,
        output_interval=h,
        input=signals,
        output=outputs,
    )

    out = tmp_path / "out.csv"
    proc = run_cosim(crankcheck, fmu, out, "--stop-time", str(stop), "--step", str(h), "--input", str(input_csv))
    assert proc.returncode == 0, proc.stderr

    ours = read_csv(str(out))  # fmpy's own CSV reader accepts the file
    prefix = "CrankshaftTorqueDVM."
    assert ours.dtype.names[0] == "time" and ours.dtype.names[-1] == "status"
    assert list(ours.dtype.names[1:-1]) == [prefix + n for n in outputs]
    assert len(ours) == len(reference) == 201
    # Same time grid, bit for bit.
    np.testing.assert_array_equal(ours["time"], reference["time"])
    assert np.all(ours["status"] == 0)
    for name in outputs:
        expected = reference[name].astype(np.float64)
        actual = ours[prefix + name]
        np.testing.assert_array_equal(actual, expected, err_msg=name)
    # The comparison is not vacuous: the processed torque moves over the run.
    assert np.ptp(ours[prefix + "crankshaftTorque"]) > 10.0


def test_record_selection_and_plain_names(crankcheck, tmp_path):
    fmu = fmu_path("CrankshaftTorqueDVM")
    out = tmp_path / "sel.csv"
    proc = run_cosim(
        crankcheck, fmu, out, "--stop-time", "0.1", "--step", "0.01",
        "--record", "crankshaftTorque,CrankshaftTorqueDVM.deviation",
    )
    assert proc.returncode == 0, proc.stderr
    data = np.genfromtxt(out, delimiter=",", names=True, deletechars="")
    assert data.dtype.names == (
        "time",
        "CrankshaftTorqueDVM.crankshaftTorque",
        "CrankshaftTorqueDVM.deviation",
        "status",
    )
    assert len(data) == 11


def test_bad_input_column_is_an_error_naming_it(crankcheck, tmp_path):
    fmu = fmu_path("CrankshaftTorqueDVM")
    bad = tmp_path / "bad.csv"
    bad.write_text("time,crankshaftTorque\n0,1\n")
    out = tmp_path / "never.csv"
    proc = run_cosim(crankcheck, fmu, out, "--input", str(bad))
    assert proc.returncode == 2
    assert 'column "crankshaftTorque"' in proc.stderr and "neither an input" in proc.stderr
    assert not out.exists()
