"""CrankshaftTorqueDVM.fmu through fmpy against the Rust chain library's causal form
(`crankcheck::chain::run_causal`, run by `examples/causal_reference.rs` on the same samples),
and its behaviour at the FMI boundary: NaN inputs, bad parameters, FMU states, several
instances, variable steps, resource locations."""

import shutil
import threading
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, simulate_fmu
from fmpy.fmi1 import FMICallException

from conftest import DVM_INPUTS, Slave, drive_and_coast_signal

REAL_OUTPUTS = [
    "crankshaftTorque",
    "torque.wheelSum",
    "torque.gearboxOutput",
    "torque.gearboxInput",
    "torque.converterEfficiency",
    "torque.oilPump",
    "torque.converter",
    "crankshaftTorqueVariant[1]",
    "crankshaftTorqueVariant[2]",
    "crankshaftTorqueVariant[3]",
    "crankshaftTorqueVariant[4]",
    "referenceTorqueFiltered",
    "deviation",
    "relativeDeviation",
]
FLAG_OUTPUTS = ["withinTolerance", "evaluationValid", "tableClamped", "inputValid"]
OUTPUTS = REAL_OUTPUTS + FLAG_OUTPUTS + ["gearboxLossIterations"]

SETTINGS = [
    {},
    {
        "finalDriveRatio": 3.5,
        "finalDriveEfficiency": 0.95,
        "gearRatio[3]": 2.1,
        "filter.order": 4,
        "filter.cutoffFrequency": 2.5,
        "inertia.engine": 0.25,
        "inertia.output": 0.3,
        "wheelGain.left": 1.02,
        "wheelOffset.right": 4.0,
        "compensateResidualLoss": False,
        "referenceDelay": 0.03,
        "tolerance": 0.03,
    },
]


def assert_close(actual, expected, name, rel=1e-9):
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, name
    scale = np.maximum(np.abs(expected), 1.0)
    error = np.abs(actual - expected) / scale
    worst = int(np.argmax(error))
    assert error[worst] <= rel, f"{name}: row {worst}: {actual[worst]!r} vs {expected[worst]!r}"


@pytest.mark.parametrize("setting", range(len(SETTINGS)))
def test_simulate_fmu_equals_the_rust_causal_chain(dvm_fmu, causal_reference, setting):
    h = 0.01
    signal = drive_and_coast_signal(h=h, duration=6.0, seed=11 + setting)
    stop = float(signal["time"][-1])
    result = simulate_fmu(
        str(dvm_fmu),
        start_values=SETTINGS[setting],
        input=signal,
        output=OUTPUTS,
        stop_time=stop,
        step_size=h,
        output_interval=h,
    )
    # fmpy records right after each fmi2DoStep(t_k), before it sets the inputs of t_(k+1):
    # the FMU still shows sample k there, so row k+1 is the causal output of sample k
    expected = causal_reference(signal, SETTINGS[setting])
    assert len(result) == len(signal)
    np.testing.assert_allclose(result["time"], signal["time"], rtol=0, atol=1e-12)
    for name in OUTPUTS:
        want = np.concatenate([expected[name][:1], expected[name][:-1]])
        if name in REAL_OUTPUTS:
            assert_close(result[name], want, name)
        else:
            np.testing.assert_array_equal(result[name].astype(int), want.astype(int), err_msg=name)
    # the run is not trivial: the plateau is evaluated and the stages do work
    assert result["evaluationValid"].any()
    assert np.ptp(result["crankshaftTorque"]) > 100.0


def run_slave(slave, signal, steps=None, outputs=OUTPUTS):
    """Sets the inputs of t_k, reads the outputs (sample k), then fmi2DoStep(t_k, h_k)."""
    t = signal["time"]
    rows = {name: [] for name in outputs}
    for k in range(len(signal)):
        for name, kind in DVM_INPUTS:
            slave.set(name, signal[name][k])
        for name in outputs:
            rows[name].append(slave.get(name))
        h = steps[k] if steps is not None else (t[k + 1] - t[k] if k + 1 < len(t) else t[1] - t[0])
        slave.fmu.doStep(currentCommunicationPoint=float(t[k]), communicationStepSize=float(h))
    return {name: np.array(v, dtype=float) for name, v in rows.items()}


def test_set_get_step_equals_the_rust_causal_chain(dvm_unzipped, causal_reference):
    signal = drive_and_coast_signal(h=0.01, duration=4.0, seed=3)
    slave = Slave(dvm_unzipped).instantiate()
    slave.initialize()
    got = run_slave(slave, signal)
    expected = causal_reference(signal)
    for name in REAL_OUTPUTS:
        assert_close(got[name], expected[name], name)
    for name in FLAG_OUTPUTS + ["gearboxLossIterations"]:
        np.testing.assert_array_equal(got[name], expected[name], err_msg=name)
    slave.free()


def test_variable_communication_steps_equal_the_rust_causal_chain(dvm_unzipped, causal_reference):
    rng = np.random.default_rng(5)
    steps = rng.choice([0.005, 0.01, 0.02], size=300)
    t = np.concatenate([[0.0], np.cumsum(steps)[:-1]])
    base = drive_and_coast_signal(h=0.01, duration=6.0, seed=9)
    signal = base[:300].copy()
    signal["time"] = t
    slave = Slave(dvm_unzipped).instantiate()
    slave.initialize()
    got = run_slave(slave, signal, steps=steps)
    expected = causal_reference(signal)
    for name in REAL_OUTPUTS:
        assert_close(got[name], expected[name], name)
    slave.free()


def test_nan_input_holds_the_last_value_and_flags_it(dvm_unzipped):
    signal = drive_and_coast_signal(h=0.01, duration=2.0, seed=4)
    bad = signal.copy()
    bad["engineSpeed"][50] = np.nan
    bad["wheelTorqueLeft"][51] = np.inf
    bad["referenceTorque"][120] = np.nan
    slave = Slave(dvm_unzipped).instantiate()
    slave.initialize()
    got = run_slave(slave, bad)
    valid = got["inputValid"].astype(bool)
    assert not valid[50] and not valid[51] and not valid[120]
    assert valid.sum() == len(bad) - 3
    for name in REAL_OUTPUTS:
        assert np.isfinite(got[name]).all(), name
    # holding the last valid value: sample 50 uses the engine speed of sample 49
    held = signal.copy()
    held["engineSpeed"][50] = signal["engineSpeed"][49]
    held["wheelTorqueLeft"][51] = signal["wheelTorqueLeft"][50]
    held["referenceTorque"][120] = signal["referenceTorque"][119]
    clean = Slave(dvm_unzipped, instance_name="clean").instantiate()
    clean.initialize()
    reference = run_slave(clean, held)
    np.testing.assert_array_equal(got["crankshaftTorque"], reference["crankshaftTorque"])
    warnings = [m for s, _, m in slave.messages if "not finite" in m]
    assert len(warnings) == 1, slave.messages
    slave.free()
    clean.free()


@pytest.mark.parametrize(
    "name, value, expected",
    [
        ("finalDriveRatio", 0.0, "finalDriveRatio"),
        ("filter.order", 0, "filter.order"),
        ("finalDriveEfficiency", 1.5, "finalDriveEfficiency"),
        ("gearRatio[2]", -3.0, "gearRatio[2]"),
        ("lossIteration.maxIterations", -1, "lossIteration.maxIterations"),
        ("lossIteration.maxIterations", 2**31 - 1, "expected an integer 1 to 1000"),
        ("gate.gear", 0, "gate.gear = 0: expected a forward gear 1 to 8 or -1 (reverse)"),
        ("gate.gear", 99, "gate.gear = 99"),
        ("gate.gear", -5, "gate.gear = -5"),
        ("table.gearboxLoss", "no_such_table.csv", "table.gearboxLoss"),
    ],
)
def test_bad_parameter_fails_exit_initialization_naming_it(dvm_unzipped, name, value, expected):
    slave = Slave(dvm_unzipped).instantiate()
    slave.fmu.setupExperiment(startTime=0.0)
    slave.set(name, value)
    slave.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        slave.fmu.exitInitializationMode()
    errors = [m for s, _, m in slave.messages if s == 3]
    assert any("fmi2ExitInitializationMode" in m and expected in m for m in errors), slave.messages
    slave.free()


def test_bad_table_is_refused_with_file_line_and_column(dvm_fmu, tmp_path):
    unzipped = Path(extract(str(dvm_fmu), unzipdir=str(tmp_path / "fmu")))
    converter = unzipped / "resources" / "converter.csv"
    lines = converter.read_text().splitlines()
    lines[2] = lines[2].split(",")[0] + ",abc"
    (unzipped / "resources" / "broken.csv").write_text("\n".join(lines) + "\n")
    slave = Slave(unzipped).instantiate()
    slave.fmu.setupExperiment(startTime=0.0)
    slave.set("table.converter", "broken.csv")
    slave.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        slave.fmu.exitInitializationMode()
    text = slave.text()
    assert "table.converter" in text and "broken.csv" in text and "3" in text and "factor" in text, text
    slave.free()


def test_a_step_beyond_the_nyquist_limit_is_filtered_bounded_and_logged_once(dvm_unzipped):
    signal = drive_and_coast_signal(h=0.01, duration=2.0, seed=21)
    steps = np.full(len(signal), 0.01)
    steps[[40, 41, 90]] = [0.02, 0.5, 3.0]  # Nyquist 25, 1, 0.17 Hz against a 30 Hz cutoff
    signal["time"] = np.concatenate([[0.0], np.cumsum(steps)[:-1]])
    slave = Slave(dvm_unzipped).instantiate()
    slave.initialize(**{"filter.cutoffFrequency": 30.0})
    got = run_slave(slave, signal, steps=steps)
    for name in REAL_OUTPUTS:
        assert np.isfinite(got[name]).all(), name
    # bounded: the filtered torque stays within the range of the wheel torque sum it filters
    wheel_sum = signal["wheelTorqueLeft"] - signal["wheelTorqueRight"]
    assert np.ptp(got["torque.wheelSum"]) <= 1.5 * np.ptp(wheel_sum)
    warnings = [m for s, _, m in slave.messages if "Nyquist" in m]
    assert len(warnings) == 1 and "filter.cutoffFrequency" in warnings[0], slave.messages
    slave.free()


def test_constant_inputs_give_constant_outputs_over_any_step_sequence(dvm_unzipped):
    # 0.01 s steps, one of 0.005 s, 0.01 s again, one of 1 us, a long one of 2 s (beyond the
    # 1 Hz filter's Nyquist limit), then 0.01 s: every output of every sample equals sample 0's.
    steps = [0.01] * 60 + [0.005] + [0.01] * 250 + [1e-6] + [0.01] * 60 + [2.0] + [0.01] * 30
    sample = drive_and_coast_signal(h=0.01, duration=2.0, seed=22)[150]
    slave = Slave(dvm_unzipped).instantiate()
    slave.initialize()
    for name, _ in DVM_INPUTS:
        slave.set(name, sample[name])
    t = 0.0
    rows = []
    for h in steps:
        rows.append([slave.get(name) for name in OUTPUTS])
        slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
    rows = np.array(rows, dtype=float)
    assert rows[0, 0] > 50.0  # a real torque, not a trivial zero
    for i, name in enumerate(OUTPUTS):
        error = np.max(np.abs(rows[:, i] - rows[0, i]))
        assert error <= 1e-9, f"{name}: {error} N·m off the constant output"
    slave.free()


def test_random_steps_from_1us_to_2s_equal_the_rust_causal_chain(dvm_unzipped, causal_reference):
    rng = np.random.default_rng(23)
    steps = np.where(rng.random(200) < 0.7, 0.01, 10.0 ** rng.uniform(-6.0, np.log10(2.0), 200))
    base = drive_and_coast_signal(h=0.01, duration=6.0, seed=24)
    signal = base[:200].copy()
    signal["time"] = np.concatenate([[0.0], np.cumsum(steps)[:-1]])
    slave = Slave(dvm_unzipped).instantiate()
    slave.initialize()
    got = run_slave(slave, signal, steps=steps)
    expected = causal_reference(signal)
    for name in REAL_OUTPUTS:
        assert_close(got[name], expected[name], name)
    for name in FLAG_OUTPUTS + ["gearboxLossIterations"]:
        np.testing.assert_array_equal(got[name], expected[name], err_msg=name)
    slave.free()


@pytest.mark.parametrize("table", ["/dev/zero", "/dev", "."])
def test_a_table_parameter_that_is_no_regular_file_is_refused(dvm_unzipped, table):
    slave = Slave(dvm_unzipped).instantiate()
    slave.fmu.setupExperiment(startTime=0.0)
    slave.set("table.gearboxLoss", table)
    slave.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        slave.fmu.exitInitializationMode()
    text = slave.text()
    assert "table.gearboxLoss" in text and "not a regular file" in text, text
    slave.free()


def test_state_round_trips_continue_bit_identically(dvm_unzipped):
    signal = drive_and_coast_signal(h=0.01, duration=3.0, seed=8)
    first, rest = signal[:120], signal[120:].copy()
    rest["time"] = signal["time"][120:]
    slave = Slave(dvm_unzipped).instantiate()
    slave.initialize(**{"referenceDelay": 0.05, "filter.order": 3})
    run_slave(slave, first, steps=np.full(len(first), 0.01))
    state = slave.fmu.getFMUstate()
    serialized = slave.fmu.serializeFMUstate(state)
    original = run_slave(slave, rest, steps=np.full(len(rest), 0.01))
    # in-memory state
    slave.fmu.setFMUstate(state)
    again = run_slave(slave, rest, steps=np.full(len(rest), 0.01))
    # serialized state, restored into a fresh instance with other parameters
    other = Slave(dvm_unzipped, instance_name="other").instantiate()
    other.initialize(**{"finalDriveRatio": 5.0})
    restored = other.fmu.deSerializeFMUstate(serialized)
    other.fmu.setFMUstate(restored)
    elsewhere = run_slave(other, rest, steps=np.full(len(rest), 0.01))
    for name in OUTPUTS:
        assert original[name].tobytes() == again[name].tobytes(), name
        assert original[name].tobytes() == elsewhere[name].tobytes(), name
    assert other.get("finalDriveRatio") == 3.075
    slave.fmu.freeFMUstate(state)
    other.fmu.freeFMUstate(restored)
    slave.free()
    other.free()


def test_two_instances_with_different_parameters_do_not_disturb_each_other(dvm_unzipped, causal_reference):
    signal = drive_and_coast_signal(h=0.01, duration=2.0, seed=12)
    a = Slave(dvm_unzipped, instance_name="a").instantiate()
    b = Slave(dvm_unzipped, instance_name="b").instantiate()
    a.initialize()
    b.initialize(**SETTINGS[1])
    rows = {"a": [], "b": []}
    t = signal["time"]
    for k in range(len(signal)):
        for slave, key in ((a, "a"), (b, "b")):
            for name, _ in DVM_INPUTS:
                slave.set(name, signal[name][k])
            rows[key].append(slave.get("crankshaftTorque"))
        for slave in (a, b):
            slave.fmu.doStep(currentCommunicationPoint=float(t[k]), communicationStepSize=0.01)
    assert_close(rows["a"], causal_reference(signal)["crankshaftTorque"], "a")
    assert_close(rows["b"], causal_reference(signal, SETTINGS[1])["crankshaftTorque"], "b")
    a.free()
    b.free()


def test_instances_run_on_different_threads(dvm_unzipped, causal_reference):
    signal = drive_and_coast_signal(h=0.01, duration=2.0, seed=13)
    results = {}

    def worker(key, parameters):
        slave = Slave(dvm_unzipped, instance_name=key).instantiate()
        slave.initialize(**parameters)
        results[key] = run_slave(slave, signal, steps=np.full(len(signal), 0.01), outputs=["crankshaftTorque"])
        slave.free()

    threads = [threading.Thread(target=worker, args=(str(i), SETTINGS[i % 2])) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for i in range(4):
        expected = causal_reference(signal, SETTINGS[i % 2])["crankshaftTorque"]
        assert_close(results[str(i)]["crankshaftTorque"], expected, f"thread {i}")


@pytest.mark.parametrize("form", ["file:{path}", "file://{path}", "file://localhost{path}"])
def test_resource_location_forms_and_percent_encoding(dvm_fmu, tmp_path, form):
    unzipped = Path(extract(str(dvm_fmu), unzipdir=str(tmp_path / "unzipped")))
    spaced = tmp_path / "dir with space" / "résumé"
    shutil.copytree(unzipped / "resources", spaced)
    encoded = spaced.as_uri()[len("file://"):]  # percent-encoded absolute path
    location = form.format(path=encoded)
    slave = Slave(unzipped)
    slave.fmu.component = _instantiate(slave, location)
    assert slave.fmu.component, slave.text()
    (unzipped / "resources" / "converter.csv").unlink()  # only the decoded location has it
    slave.initialize()
    slave.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    assert np.isfinite(slave.get("crankshaftTorque"))
    slave.free()


def _instantiate(slave, location):
    from ctypes import byref

    slave.fmu.callbacks = slave.callbacks
    return slave.fmu.fmi2Instantiate(
        b"uri", 1, slave.md.guid.encode(), location.encode(), byref(slave.callbacks), 0, 0
    )


def test_model_exchange_request_is_refused(dvm_unzipped):
    from ctypes import byref

    slave = Slave(dvm_unzipped)
    location = (Path(dvm_unzipped) / "resources").as_uri()
    component = slave.fmu.fmi2Instantiate(
        b"me", 0, slave.md.guid.encode(), location.encode(), byref(slave.callbacks), 0, 0
    )
    assert not component
    assert "Co-Simulation only" in slave.text() and "fmi2ModelExchange" in slave.text()
