"""The plant FMUs (DriverScenario, EngineEcm, Driveline) through fmpy.

* `fmpy.validate_fmu` finds no problem in any of them;
* `fmpy.simulate_fmu` with the inputs of `fmus/<Name>/<Name>_in.csv` reproduces
  `fmus/<Name>/<Name>_ref.csv` (written by `cargo xtask gen plant-refs` from the Rust plant models,
  so this compares the FMU binaries driven by fmpy with the models run directly);
* determinism: the same `seed` gives bit-identical results, another seed changes only the sensor
  noise;
* the Driveline's energy balance closes, its reported torques fit together and its sensors carry
  the half-shaft torque as documented;
* the EngineEcm's CAN delay is a pure shift of whole samples when it is a multiple of the step.

Run from the repository root: `.venv/bin/python -m pytest tests/test_plant_fmus.py`.
The FMUs come from `cargo xtask fmus` (`$CARGO_TARGET_DIR/fmus` or `target/fmus`).
"""

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parents[1]
PLANTS = ["DriverScenario", "EngineEcm", "Driveline"]
# Reference step and stop time of `cargo xtask gen plant-refs`.
EXPERIMENT = {"DriverScenario": (0.1, 196.3), "EngineEcm": (0.01, 20.0), "Driveline": (0.01, 20.0)}


def target_dir() -> Path:
    env = os.environ.get("CARGO_TARGET_DIR")
    if env:
        path = Path(env)
        return path if path.is_absolute() else ROOT / path
    return ROOT / "target"


def fmu_path(name: str) -> Path:
    path = target_dir() / "fmus" / f"{name}.fmu"
    if not path.is_file():
        subprocess.run(["cargo", "xtask", "fmus"], cwd=ROOT, check=True)
    assert path.is_file(), f"{path} is missing after `cargo xtask fmus`"
    return path


def reference(name: str) -> np.ndarray:
    return np.genfromtxt(ROOT / "fmus" / name / f"{name}_ref.csv", delimiter=",", names=True)


def run(name: str, **kwargs) -> np.ndarray:
    step, stop = EXPERIMENT[name]
    inputs = ROOT / "fmus" / name / f"{name}_in.csv"
    return simulate_fmu(
        str(fmu_path(name)),
        start_time=0.0,
        stop_time=stop,
        output_interval=step,
        input=read_csv(str(inputs)) if inputs.is_file() else None,
        **kwargs,
    )


@pytest.mark.parametrize("name", PLANTS)
def test_validate_fmu_finds_no_problem(name):
    assert validate_fmu(str(fmu_path(name))) == []


@pytest.mark.parametrize("name", PLANTS)
def test_simulation_reproduces_the_reference(name):
    result = run(name)
    ref = reference(name)
    assert len(result) == len(ref)
    for column in ref.dtype.names:
        actual = result[column].astype(float)
        expected = ref[column]
        scale = max(1.0, float(np.max(np.abs(expected))))
        np.testing.assert_allclose(actual, expected, rtol=0, atol=1e-9 * scale, err_msg=column)


def test_reference_covers_the_scenario():
    """The references are not trivial: the plateau, full load and the coast-down are in them."""
    ecm = reference("EngineEcm")
    assert np.any(np.isclose(ecm["trueCrankshaftTorque"], 250.0))
    assert ecm["trueCrankshaftTorque"].min() < -20.0  # fuel-cut drag
    line = reference("Driveline")
    assert line["engineSpeed"].max() * 30 / np.pi > 5400.0
    driver = reference("DriverScenario")
    assert set(np.unique(driver["torqueRequest"])) >= {0.0, 20.0, 60.0, 250.0, 300.0, 350.0, 400.0}


NOISE_COLUMNS = {"wheelTorqueLeft", "wheelTorqueRight"}


def test_same_seed_is_bit_identical_and_another_seed_changes_only_the_noise():
    a = run("Driveline", start_values={"seed": 5, "sensor.noiseStdDev": 2.0})
    b = run("Driveline", start_values={"seed": 5, "sensor.noiseStdDev": 2.0})
    c = run("Driveline", start_values={"seed": 6, "sensor.noiseStdDev": 2.0})
    assert a.tobytes() == b.tobytes()
    for column in a.dtype.names:
        if column in NOISE_COLUMNS:
            assert not np.array_equal(a[column], c[column]), column
            # The difference is noise of σ = 2 N·m per sensor: σ of the difference ≈ 2√2.
            spread = np.std(a[column] - c[column])
            assert 2.2 < spread < 3.4, (column, spread)
        else:
            assert np.array_equal(a[column], c[column]), column


NOMINAL = {"sensor.noiseStdDev": 0.0}
# A car further from the nominal data, on a hill, with sensor errors and an accessory load.
OFF_NOMINAL = {
    "sensor.noiseStdDev": 0.0,
    "truth.gearboxLossScale": 1.3,
    "truth.oilPumpLossScale": 0.7,
    "truth.inertiaScale": 1.15,
    "accessoryTorque": 8.0,
    "road.grade": 0.04,
    "vehicleMass": 1900.0,
    "sensor.gainLeft": 1.02,
    "sensor.gainRight": 0.97,
    "sensor.offsetLeft": 3.0,
    "sensor.offsetRight": -4.0,
    "initialOilTemperature": 340.0,
}


@pytest.mark.parametrize("parameters", [NOMINAL, OFF_NOMINAL], ids=["nominal", "off-nominal"])
def test_energy_balance_and_torque_identities(parameters):
    """Over the reference run, the crankshaft's work equals what went into losses, brake, accessory
    and road plus the change of kinetic and elastic energy (to 1e-6 of the work); the torques the
    FMU reports fit together (gearbox input = turbine + lock-up clutch), and the sensors carry
    half the half-shafts' torque each, the right one inverted, with their gains and offsets."""
    result = run("Driveline", start_values=parameters)
    p = {
        "sensor.gainLeft": 1.0,
        "sensor.gainRight": 1.0,
        "sensor.offsetLeft": 0.0,
        "sensor.offsetRight": 0.0,
    } | parameters
    work = result["trueEngineWork"]
    stored = result["trueStoredEnergy"]
    imbalance = work - result["trueDissipatedEnergy"] - (stored - stored[0])
    assert abs(work[-1]) > 1e5
    assert np.max(np.abs(imbalance)) < 1e-6 * np.max(np.abs(work)), np.max(np.abs(imbalance))
    np.testing.assert_allclose(
        result["trueGearboxInputTorque"],
        result["trueConverterTurbineTorque"] + result["trueLockupClutchTorque"],
        rtol=1e-12,
        atol=1e-9,
    )
    wheel = result["trueWheelTorque"]
    left = (result["wheelTorqueLeft"] - p["sensor.offsetLeft"]) / p["sensor.gainLeft"]
    right = -(result["wheelTorqueRight"] - p["sensor.offsetRight"]) / p["sensor.gainRight"]
    np.testing.assert_allclose(left, wheel / 2, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(right, wheel / 2, rtol=1e-9, atol=1e-9)
    # Both driving and coasting were exercised; every loss is a loss.
    assert wheel.max() > 1000.0 and wheel.min() < -100.0
    for column in ("trueOilPumpLoss", "trueGearboxLoss", "trueFinalDriveLoss"):
        assert result[column].min() >= 0.0, column
    assert not result["trueTableClamped"].any()


def test_can_delay_is_a_shift_of_whole_samples():
    """ecm.canDelay = 5 steps: referenceTorque(t_k) = undelayed referenceTorque(t_{k−5})."""
    delayed = run("EngineEcm", start_values={"ecm.canDelay": 0.05})
    undelayed = run("EngineEcm", start_values={"ecm.canDelay": 0.0})
    assert np.array_equal(delayed["trueCrankshaftTorque"], undelayed["trueCrankshaftTorque"])
    ref_d = delayed["referenceTorque"]
    ref_u = undelayed["referenceTorque"]
    np.testing.assert_array_equal(ref_d[5:], ref_u[:-5])
    np.testing.assert_array_equal(ref_d[:5], np.full(5, ref_u[0]))
    # Fired: the gain error (2 %) and the VVT step (3 N·m) show; in fuel cut the ECM is exact.
    truth = undelayed["trueCrankshaftTorque"]
    fired = read_csv(str(ROOT / "fmus/EngineEcm/EngineEcm_in.csv"))["torqueRequest"] > 0
    held = np.concatenate([[fired[0]], fired[:-1]])
    assert np.array_equal(ref_u[~held], truth[~held])
    np.testing.assert_allclose(np.abs(ref_u[held] - 1.02 * truth[held]), 3.0, rtol=0, atol=1e-9)
    assert held.sum() > 100 and (~held).sum() > 100


def test_three_plants_coupled_without_algebraic_loop():
    """DriverScenario → EngineEcm → Driveline → (engineSpeed) → EngineEcm, stepped by hand with
    fmpy's FMU2Slave in Jacobi order (every output read before any input is set): the coupled run
    reproduces the Rust coupled run that wrote the `_in.csv` files."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    slaves, refs = {}, {}
    for name in PLANTS:
        path = str(fmu_path(name))
        description = read_model_description(path)
        refs[name] = {v.name: v.valueReference for v in description.modelVariables}
        slave = FMU2Slave(
            guid=description.guid,
            unzipDirectory=extract(path),
            modelIdentifier=description.coSimulation.modelIdentifier,
            instanceName=name,
        )
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slaves[name] = slave
    driver, ecm, line = (slaves[n] for n in PLANTS)
    d, e, l = (refs[n] for n in PLANTS)

    def connect():
        request = driver.getReal([d["torqueRequest"]])[0]
        gear = driver.getInteger([d["gearRequest"]])[0]
        lockup = driver.getBoolean([d["lockupCommand"]])[0]
        torque = ecm.getReal([e["trueCrankshaftTorque"]])[0]
        speed = line.getReal([l["engineSpeed"]])[0]
        ecm.setReal([e["torqueRequest"], e["engineSpeed"]], [request, speed])
        line.setReal([l["trueCrankshaftTorque"]], [torque])
        line.setInteger([l["gearRequest"]], [gear])
        line.setBoolean([l["lockupCommand"]], [lockup])
        return torque, speed

    # Initialization in dependency order, as the Rust run: the Driveline's engine speed follows
    # from its parameters, the engine's initial torque from its inputs, and the Driveline's initial
    # half-shaft twist from that torque.
    connect()
    driver.exitInitializationMode()
    ecm.setReal([e["engineSpeed"]], [line.getReal([l["engineSpeed"]])[0]])
    ecm.exitInitializationMode()
    line.setReal([l["trueCrankshaftTorque"]], [ecm.getReal([e["trueCrankshaftTorque"]])[0]])
    line.exitInitializationMode()
    h, steps = 0.01, 2000
    torques, speeds = [], []
    for k in range(steps + 1):
        torque, speed = connect()
        torques.append(torque)
        speeds.append(speed)
        if k < steps:
            t = k * h
            for slave in slaves.values():
                slave.doStep(currentCommunicationPoint=t, communicationStepSize=(k + 1) * h - t)
    for slave in slaves.values():
        slave.terminate()
        slave.freeInstance()
    expected_speed = read_csv(str(ROOT / "fmus/EngineEcm/EngineEcm_in.csv"))["engineSpeed"]
    expected_torque = read_csv(str(ROOT / "fmus/Driveline/Driveline_in.csv"))["trueCrankshaftTorque"]
    np.testing.assert_allclose(speeds, expected_speed, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(torques, expected_torque, rtol=1e-12, atol=1e-9)
