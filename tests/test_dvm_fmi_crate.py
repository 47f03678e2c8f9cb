"""CrankshaftTorqueDVM.fmu loaded by another importer, the Rust `fmi` crate (0.8, FMI 2.0
bindings generated from the standard's headers): `examples/fmi_crate_import.rs` runs the
packaged .fmu (set inputs of t_k, get outputs, fmi2DoStep) and must give the Rust chain
library's causal outputs."""

import os
import subprocess

import numpy as np
import pytest

from conftest import ROOT, drive_and_coast_signal, read_output_csv, target_dir, write_input_csv


def test_fmi_crate_run_equals_the_rust_causal_chain(dvm_fmu, causal_reference, tmp_path):
    build = subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "crankshaft_torque_dvm", "--example", "fmi_crate_import"],
        cwd=ROOT,
        env=dict(os.environ),
        capture_output=True,
        text=True,
    )
    if build.returncode != 0:
        pytest.fail(f"building the fmi crate importer failed:\n{build.stderr}")
    signal = drive_and_coast_signal(h=0.01, duration=3.0, seed=23)
    signal["engineSpeed"][100] = np.nan
    write_input_csv(tmp_path / "in.csv", signal)
    exe = target_dir() / "release" / "examples" / "fmi_crate_import"
    run = subprocess.run(
        [str(exe), str(dvm_fmu), str(tmp_path / "in.csv"), str(tmp_path / "out.csv")], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    got = read_output_csv(tmp_path / "out.csv")
    expected = causal_reference(signal)
    for name in ["crankshaftTorque", "torque.gearboxInput", "referenceTorqueFiltered"]:
        want = expected[name]
        error = np.abs(got[name] - want) / np.maximum(np.abs(want), 1.0)
        assert error.max() <= 1e-9, f"{name}: worst row {int(error.argmax())}"
    np.testing.assert_array_equal(got["inputValid"], expected["inputValid"])
    assert got["inputValid"][100] == 0 and got["inputValid"].sum() == len(signal) - 1
