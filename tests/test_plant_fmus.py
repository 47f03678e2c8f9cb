"""The plant FMUs (DriverScenario, EngineEcm, Driveline) through fmpy.

* `fmpy.validate_fmu` finds no problem in any of them;
* `fmpy.simulate_fmu` with the inputs of `fmus/<Name>/<Name>_in.csv` reproduces
  `fmus/<Name>/<Name>_ref.csv` (written by `cargo xtask gen plant-refs` from the Rust plant models,
  so this compares the FMU binaries driven by fmpy with the models run directly);
* determinism: the same `seed` gives bit-identical results, another seed changes only the sensor
  noise;
* the Driveline's energy balance closes, its reported torques fit together and its sensors carry
  the half-shaft torque as documented;
* the EngineEcm's CAN delay is a pure shift of whole samples when it is a multiple of the step;
* the DriverScenario's closed-loop driver (scenario 4) follows the WLTC class 3b trace on a
  point-mass car written here in numpy.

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
EXPERIMENT = {"DriverScenario": (0.1, 190.3), "EngineEcm": (0.01, 20.0), "Driveline": (0.01, 20.0)}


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
# The CAN frames' jitter draws from the seed too (measurement channels 2-7).
JITTER_COLUMNS = {"canEngineSpeed", "canTurbineSpeed", "canGearboxOutputSpeed", "canGear", "canLockupClosed", "canOilTemperature"}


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
        elif column not in JITTER_COLUMNS:
            assert np.array_equal(a[column], c[column]), column


# The sensors' dynamic effects off: the signals are then gain x torque + offset exactly.
IDEAL_SENSORS = {
    "sensor.noiseStdDev": 0.0,
    "sensor.bandwidth": 0.0,
    "sensor.rippleAmplitude": 0.0,
    "sensor.offsetDrift": 0.0,
}
NOMINAL = dict(IDEAL_SENSORS)
# A car further from the nominal data, on a hill, with sensor errors and an accessory load.
OFF_NOMINAL = IDEAL_SENSORS | {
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
    """ecm.canDelay = 5 steps: referenceTorque(t_k) = undelayed referenceTorque(t_{k−5}).
    Without quantization and without the ECM's own model lag, the reference is the truth's image."""
    plain = {"ecm.canResolution": 0.0, "ecm.modelTimeConstant": 0.0}
    delayed = run("EngineEcm", start_values={"ecm.canDelay": 0.05, **plain})
    undelayed = run("EngineEcm", start_values={"ecm.canDelay": 0.0, **plain})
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


# The demo car's full-load curve (rpm, N·m) and fuel-cut drag, as documented in
# crates/plant/src/vehicle_data.rs, for the point-mass car below.
FULL_LOAD = ([700, 1000, 1250, 1500, 4500, 5500, 6000, 6500, 7000],
             [140, 200, 280, 350, 350, 320, 295, 260, 200])
RATIOS = [5.250, 3.029, 1.950, 1.457, 1.221, 1.000, 0.809, 0.673]


def test_driver_follows_the_wltc_on_a_point_mass_car():
    """DriverScenario scenario 4 through fmpy's FMU2Slave, its loop closed by a point-mass car
    written here (1700 kg, r 0.32 m, η 0.9, c_r 0.012, C_dA 0.68 m², ρ 1.2, a 0.1 s engine lag,
    engine speed at least 750 rpm, shifts of 0.3 s): the car follows the trace (committed as
    crates/plant/data/wltc_class3.csv) within ±2 km/h for at least 98 % of the 1800 s, pedal and
    brake are never both on, and the gear requests use the schedule's gears."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    lines = (ROOT / "crates/plant/data/wltc_class3.csv").read_text().splitlines()
    rows = [line for line in lines if not line.startswith("#")]
    assert rows[0] == "time_s,speed_km_h"
    trace = np.genfromtxt(rows, delimiter=",", names=True)
    assert len(trace) == 1801
    # Published figures for class 3b: 23.27 km, 131.3 km/h.
    assert abs(np.trapezoid(trace["speed_km_h"] / 3.6, trace["time_s"]) / 1000 - 23.27) < 0.005
    assert trace["speed_km_h"].max() == 131.3

    path = str(fmu_path("DriverScenario"))
    description = read_model_description(path)
    vr = {v.name: v.valueReference for v in description.modelVariables}
    slave = FMU2Slave(guid=description.guid, unzipDirectory=extract(path),
                      modelIdentifier="DriverScenario", instanceName="driver")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.setInteger([vr["scenario"]], [4])
    v, tau, gear, pending = 0.0, 0.0, 1, 0.0

    def engine_speed():
        return max(v / 0.32 * RATIOS[gear - 1] * 3.075, 750 * np.pi / 30)

    def set_inputs():
        slave.setReal([vr["vehicleSpeed"], vr["engineSpeed"]], [v, engine_speed()])
        slave.setInteger([vr["gear"]], [gear])

    set_inputs()
    slave.exitInitializationMode()
    h, steps = 0.05, 36000
    errors, requested = [], set()
    outputs = [vr[n] for n in ("torqueRequest", "pedal", "brakeTorque")]
    for k in range(steps + 1):
        request, pedal, brake = slave.getReal(outputs)
        gear_request = slave.getInteger([vr["gearRequest"]])[0]
        assert pedal == 0.0 or brake == 0.0, (k, pedal, brake)
        requested.add(gear_request)
        errors.append(np.interp(k * h, trace["time_s"], trace["speed_km_h"]) - v * 3.6)
        if k == steps:
            break
        set_inputs()
        slave.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        # The car's step with the outputs read at the step's start.
        omega = engine_speed()
        n = omega * 30 / np.pi
        target = min(request, np.interp(n, *FULL_LOAD)) if request > 0 else -(
            18 + 2.5 * n / 1000 + 0.2 * (n / 1000) ** 2)
        tau += (target - tau) * (1 - np.exp(-h / 0.1))
        drive = tau * RATIOS[gear - 1] * 3.075 * 0.9 / 0.32
        rolling, aero = 0.012 * 1700 * 9.81, 0.5 * 1.2 * 0.68 * v * v
        if v <= 0 and drive <= rolling + brake / 0.32:
            v = 0.0
        else:
            v = max(0.0, v + (drive - rolling - aero - brake / 0.32) / 1700 * h)
        if gear_request != gear:
            pending += h
            if pending >= 0.3 - 1e-9:
                gear, pending = gear_request, 0.0
        else:
            pending = 0.0
    slave.terminate()
    slave.freeInstance()
    errors = np.abs(errors)
    share = np.mean(errors <= 2.0)
    assert share >= 0.98, (share, errors.max())
    assert requested >= {1, 2, 3, 4, 5, 6}, requested


def test_unit_seed_draws_a_car_and_zero_is_nominal():
    """`unitSeed` 0 is the nominal car (the parameter's default); the same seed gives the same
    car bit for bit; two seeds give two cars, in the Driveline's losses and sensors and in the
    EngineEcm's modeled torque."""
    nominal = run("Driveline")
    zero = run("Driveline", start_values={"unitSeed": 0})
    assert nominal.tobytes() == zero.tobytes()
    a = run("Driveline", start_values={"unitSeed": 11})
    b = run("Driveline", start_values={"unitSeed": 11})
    c = run("Driveline", start_values={"unitSeed": 12})
    assert a.tobytes() == b.tobytes()
    for column in ("trueGearboxLoss", "trueOilPumpLoss", "wheelTorqueLeft", "engineSpeed"):
        assert not np.array_equal(a[column], c[column]), column
        assert not np.array_equal(a[column], nominal[column]), column
    ecm_a = run("EngineEcm", start_values={"unitSeed": 11})
    ecm_c = run("EngineEcm", start_values={"unitSeed": 12})
    ecm_0 = run("EngineEcm")
    # The truth is the engine's; the unit's ECM errors show in the reference only.
    assert np.array_equal(ecm_a["trueCrankshaftTorque"], ecm_0["trueCrankshaftTorque"])
    assert not np.array_equal(ecm_a["referenceTorque"], ecm_c["referenceTorque"])


def test_hub_sensors_show_bandwidth_ripple_and_drift():
    """With the default measurement effects the signals differ from gain x torque + offset by
    the filter's lag, the ripple with the wheel's revolutions and the offset drift (5 K above
    20 degC x 0.05 N.m/K = 0.25 N.m), and not by more than a few N.m."""
    ideal = run("Driveline", start_values=IDEAL_SENSORS)
    real = run("Driveline", start_values={"sensor.noiseStdDev": 0.0})
    wheel = ideal["trueWheelTorque"]
    np.testing.assert_array_equal(wheel, real["trueWheelTorque"])
    difference = real["wheelTorqueLeft"] - ideal["wheelTorqueLeft"]
    assert 0.3 < np.sqrt(np.mean(difference**2)) < 5.0, np.sqrt(np.mean(difference**2))
    # The ripple turns with the wheel: its share of the difference changes sign.
    assert difference.min() < 0.0 < difference.max()
    drift_only = run("Driveline", start_values=IDEAL_SENSORS | {"sensor.offsetDrift": 0.05})
    np.testing.assert_allclose(drift_only["wheelTorqueLeft"] - ideal["wheelTorqueLeft"], 0.25, atol=1e-9)


def test_can_signals_are_the_speeds_late_quantized_and_held():
    """The `can…` outputs: the toothed-wheel speeds, the gear, the lock-up state and the oil
    temperature as a bus logger records them: held between 10 ms frames, 0.25 rpm steps, about
    20 ms late (plus the speed sensors' edge latency), so they follow the exact signals shifted
    by 2 to 3 steps of 10 ms."""
    result = run("Driveline")
    exact, can = result["engineSpeed"], result["canEngineSpeed"]
    resolution = np.pi / 120.0
    steps = np.round(can / resolution)
    np.testing.assert_allclose(can, steps * resolution, rtol=0, atol=1e-9)
    errors = {lag: np.sqrt(np.mean((can[lag:] - exact[: len(exact) - lag]) ** 2)) for lag in range(0, 6)}
    best = min(errors, key=errors.get)
    assert best in (2, 3), errors
    assert errors[best] < 0.01 * np.max(exact), errors
    assert errors[0] > errors[best]
    np.testing.assert_allclose(result["canGearboxOutputSpeed"][3:], result["gearboxOutputSpeed"][:-3], rtol=0.02, atol=0.5)
    assert np.all(result["canGear"] == 3)
    assert np.all(result["canLockupClosed"])
    np.testing.assert_allclose(result["canOilTemperature"], np.round(result["canOilTemperature"]), atol=1e-9)
    assert np.max(np.abs(result["canOilTemperature"] - result["oilTemperature"])) <= 0.5 + 0.2
