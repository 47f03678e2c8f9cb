"""The fmpy examples (`examples/fmpy/`) run, and their results are right.

* `dvm_on_log.py`: the DVM FMU on the example log through fmpy, with the inputs built from
  vehicle.toml's nomination by `crankcheck_fmpy.py`, equals the Rust chain's causal run on the
  same samples (fmpy records sample k at t_(k+1), the FMU's documented timing);
* `cutoff_sweep.py`: the plateau deviations at each cutoff are the log's known ECM error (the
  example log's reference reads 1.5 % high: `τ_ref = 1.015·τ_true(t − 30 ms)`);
* `demo_system_ssp.py`: the demo system runs in fmpy.ssp and the DVM follows the true torque;
* `crankcheck cosim DVM.fmu --log LOG --vehicle vehicle.toml` (the master's replay of the same
  log) gives the same rows as `dvm_on_log.py`'s fmpy run and the Rust causal chain.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, packaged_fmu, read_output_csv, target_dir

EXAMPLES = ROOT / "examples" / "fmpy"
sys.path.insert(0, str(EXAMPLES))

import crankcheck_fmpy as cf  # noqa: E402

LOG = ROOT / "examples" / "logs" / "thesis_3rd_gear.csv"
VEHICLE = ROOT / "examples" / "vehicle" / "vehicle.toml"
REAL_OUTPUTS = [
    "crankshaftTorque",
    "torque.wheelSum",
    "torque.gearboxOutput",
    "torque.gearboxInput",
    "torque.oilPump",
    "crankshaftTorqueVariant[1]",
    "crankshaftTorqueVariant[4]",
    "referenceTorqueFiltered",
    "deviation",
]


@pytest.fixture(scope="module")
def crankcheck() -> Path:
    """The debug `crankcheck` binary, built (or found up to date) by cargo right here."""
    build = subprocess.run(["cargo", "build", "--quiet", "--bin", "crankcheck"], cwd=ROOT, capture_output=True, text=True)
    if build.returncode != 0:
        pytest.fail(f"building crankcheck failed:\n{build.stderr}")
    exe = target_dir() / "debug" / "crankcheck"
    assert exe.is_file()
    return exe


def assert_close(actual, expected, name, rel=1e-9):
    scale = np.maximum(np.abs(expected), 1.0)
    error = np.abs(actual - expected) / scale
    worst = int(np.argmax(error))
    assert error[worst] <= rel, f"{name}: row {worst}: {actual[worst]!r} vs {expected[worst]!r}"


def test_helper_converts_units_and_types_as_nominated():
    vehicle = cf.load_vehicle(VEHICLE)
    log = cf.read_log(LOG, vehicle)
    with open(LOG) as f:
        header = f.readline().strip().split(",")
        first = f.readline().strip().split(",")
    cell = dict(zip(header, first))
    # Hand conversions of the first row: rpm → rad/s, °C → K, flags and gears typed.
    assert log["engineSpeed"][0] == float(cell["sVcEc_n_Eng"]) * np.pi / 30.0
    assert log["oilTemperature"][0] == float(cell["sVcTc_T_Atf"]) + 273.15
    assert log["wheelTorqueRight"][0] == float(cell["sVcWts_Tq_WhlFR"])
    assert log.dtype["gear"] == np.int32 and log["gear"][0] == int(cell["sVcTc_D_GearAT"])
    assert log.dtype["lockupClosed"] == np.bool_ and bool(log["lockupClosed"][0])
    values = cf.start_values(vehicle)
    assert values["gearRatio[3]"] == 1.95
    assert values["gate.minOilTemperature"] == 70.0 + 273.15
    assert Path(values["table.gearboxLoss"]).is_file()


def test_helper_names_a_missing_column(tmp_path):
    vehicle = cf.load_vehicle(VEHICLE)
    bad = tmp_path / "log.csv"
    bad.write_text("time,x\n0,1\n")
    with pytest.raises(cf.VehicleError, match="sVcWts_Tq_WhlFL"):
        cf.read_log(bad, vehicle)


def test_dvm_on_log_equals_the_rust_causal_chain(causal_reference):
    import dvm_on_log

    fmu = packaged_fmu("CrankshaftTorqueDVM")
    result, vehicle = dvm_on_log.run(LOG, VEHICLE, fmu)
    log = cf.read_log(LOG, vehicle)
    expected = causal_reference(log, cf.start_values(vehicle))
    assert len(result) == len(log)
    for name in REAL_OUTPUTS:
        want = np.concatenate([expected[name][:1], expected[name][:-1]])
        assert_close(result[name], want, name)
    want = np.concatenate([expected["evaluationValid"][:1], expected["evaluationValid"][:-1]])
    np.testing.assert_array_equal(result["evaluationValid"].astype(int), want.astype(int))
    assert result["evaluationValid"].sum() > 1000


def test_dvm_on_log_script_writes_its_plot(tmp_path):
    fmu = packaged_fmu("CrankshaftTorqueDVM")
    out = tmp_path / "plot.png"
    subprocess.run(
        [sys.executable, str(EXAMPLES / "dvm_on_log.py"), "--fmu", str(fmu), "--out", str(out)],
        check=True,
        capture_output=True,
        cwd=tmp_path,
    )
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert out.stat().st_size > 20_000  # axes, three curves and a band, not an empty figure


def test_cutoff_sweep_finds_the_logs_known_ecm_error():
    import cutoff_sweep

    fmu = packaged_fmu("CrankshaftTorqueDVM")
    table = cutoff_sweep.sweep(LOG, VEHICLE, fmu, [1.0, 2.0])
    assert set(table["cutoff_Hz"]) == {1.0, 2.0}
    thesis = table[(table["level_Nm"] > 240) & (table["duration_s"] >= 3.0)]
    assert len(thesis) >= 6  # 250, 300, 350 N·m at both cutoffs
    # processed − reference = τ_true − 1.015·τ_true ≈ −1.48 % of the reference
    assert np.all(np.abs(thesis["mean_deviation_pct"] - (-1.48)) < 0.3), thesis


def test_demo_system_runs_in_fmpy_ssp():
    import demo_system_ssp

    result = demo_system_ssp.run(ROOT / "examples" / "thesis" / "thesis.ssd", 0.01, 6.0)
    t = result["time"]
    late = (t > 4.0) & (t < 6.0)  # after fmpy's zero-input start transient
    truth = result["engine.trueCrankshaftTorque"][late]
    processed = result["dvm.crankshaftTorque"][late]
    assert np.ptp(truth) > 1.0 or np.mean(np.abs(truth)) > 10.0
    assert np.mean(np.abs(processed - truth)) < 0.05 * np.mean(np.abs(truth)) + 5.0


def test_cosim_log_replay_equals_fmpy_and_the_rust_causal_chain(crankcheck, tmp_path, causal_reference):
    import dvm_on_log

    fmu = packaged_fmu("CrankshaftTorqueDVM")
    out = tmp_path / "replay.csv"
    run = subprocess.run(
        [str(crankcheck), "cosim", str(fmu), "--log", str(LOG), "--vehicle", str(VEHICLE), "-o", str(out), "--quiet"],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    table = read_output_csv(out)
    result, vehicle = dvm_on_log.run(LOG, VEHICLE, fmu)
    # Both masters record the row t0 after initialization and the row t_(k+1) after
    # doStep(t_k, h) with sample k's inputs set: the same rows, one per log sample.
    assert len(table["time"]) == len(result)
    np.testing.assert_allclose(table["time"], result["time"], rtol=0, atol=1e-9)
    assert np.all(table["status"] == 0)
    for name in REAL_OUTPUTS:
        assert_close(table[f"CrankshaftTorqueDVM.{name}"], result[name], name)
    valid = table["CrankshaftTorqueDVM.evaluationValid"]
    np.testing.assert_array_equal(valid.astype(int), result["evaluationValid"].astype(int))
    # The Rust chain's causal run on the same samples: row k+1 holds sample k.
    log = cf.read_log(LOG, vehicle)
    expected = causal_reference(log, cf.start_values(vehicle))
    for name in REAL_OUTPUTS:
        want = np.concatenate([expected[name][:1], expected[name][:-1]])
        assert_close(table[f"CrankshaftTorqueDVM.{name}"], want, name)
    assert valid.sum() > 1000

