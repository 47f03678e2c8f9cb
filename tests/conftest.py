"""Shared fixtures of the Python tests: where the packaged FMUs are, the demo vehicle's
tables inside the DVM FMU, and the Rust chain library's causal reference outputs.

The FMUs come from `cargo xtask fmus` (`$CARGO_TARGET_DIR/fmus` or `target/fmus`). A missing
FMU fails the tests that need it (it is never skipped): run `cargo xtask fmus` first, or
`cargo xtask test`, which does.
"""

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
DVM = "CrankshaftTorqueDVM"

# Inputs of CrankshaftTorqueDVM (`docs/interface.md`) with their numpy types in an fmpy input signal.
DVM_INPUTS = [
    ("wheelTorqueLeft", np.float64),
    ("wheelTorqueRight", np.float64),
    ("engineSpeed", np.float64),
    ("turbineSpeed", np.float64),
    ("gearboxOutputSpeed", np.float64),
    ("gear", np.int32),
    ("oilTemperature", np.float64),
    ("lockupClosed", np.bool_),
    ("referenceTorque", np.float64),
]


def target_dir() -> Path:
    env = os.environ.get("CARGO_TARGET_DIR")
    if env:
        path = Path(env)
        return path if path.is_absolute() else ROOT / path
    return ROOT / "target"


def fmu_dir() -> Path:
    return target_dir() / "fmus"


def expected_fmus() -> list[str]:
    """Every FMU crate under fmus/ that has its modelDescription/<Name>.xml."""
    names = []
    for crate in sorted((ROOT / "fmus").iterdir()):
        if (crate / "Cargo.toml").is_file() and (ROOT / "modelDescription" / f"{crate.name}.xml").is_file():
            names.append(crate.name)
    return names


def packaged_fmu(name: str) -> Path:
    path = fmu_dir() / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} is missing: run `cargo xtask fmus` (or `cargo xtask test`) first")
    return path


def pytest_generate_tests(metafunc):
    if "fmu_name" in metafunc.fixturenames:
        metafunc.parametrize("fmu_name", expected_fmus())


@pytest.fixture(scope="session")
def dvm_fmu() -> Path:
    return packaged_fmu(DVM)


@pytest.fixture(scope="session")
def dvm_unzipped(dvm_fmu, tmp_path_factory) -> Path:
    """The DVM FMU extracted once per session (read-only use)."""
    from fmpy import extract

    return Path(extract(str(dvm_fmu), unzipdir=str(tmp_path_factory.mktemp("dvm"))))


@pytest.fixture(scope="session")
def dvm_resources(dvm_unzipped) -> Path:
    return dvm_unzipped / "resources"


def signal_array(time: np.ndarray, values: dict) -> np.ndarray:
    """An fmpy input signal (structured array) of the DVM inputs."""
    dtype = [("time", np.float64)] + DVM_INPUTS
    signal = np.zeros(len(time), dtype=dtype)
    signal["time"] = time
    for name, _ in DVM_INPUTS:
        signal[name] = values[name]
    return signal


def write_input_csv(path: Path, signal: np.ndarray) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(signal.dtype.names)
        for row in signal:
            writer.writerow([repr(float(x)) if isinstance(x, (float, np.floating)) else int(x) for x in row])


def read_output_csv(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in data]) for i, name in enumerate(header)}


@pytest.fixture(scope="session")
def causal_reference(tmp_path_factory, dvm_resources):
    """Runs `examples/causal_reference.rs` (the Rust chain library's `run_causal`) on a signal:
    `reference(signal, parameters={}) -> {column: array}`."""
    env = dict(os.environ)
    build = subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "crankshaft_torque_dvm", "--example", "causal_reference"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    if build.returncode != 0:
        pytest.fail(f"building the causal reference failed:\n{build.stderr}")
    exe = target_dir() / "release" / "examples" / "causal_reference"
    work = tmp_path_factory.mktemp("reference")
    counter = [0]

    def reference(signal: np.ndarray, parameters: dict | None = None) -> dict:
        counter[0] += 1
        inp = work / f"in{counter[0]}.csv"
        out = work / f"out{counter[0]}.csv"
        write_input_csv(inp, signal)
        args = [str(exe), "--input", str(inp), "--output", str(out), "--resources", str(dvm_resources)]
        for name, value in (parameters or {}).items():
            if isinstance(value, bool):
                value = int(value)
            args.append(f"{name}={value!r}" if isinstance(value, float) else f"{name}={value}")
        result = subprocess.run(args, capture_output=True, text=True)
        if result.returncode != 0:
            pytest.fail(f"causal_reference failed:\n{result.stderr}")
        return read_output_csv(out)

    return reference


def drive_and_coast_signal(h: float = 0.01, duration: float = 8.0, seed: int = 7, lockup=True) -> np.ndarray:
    """A 3rd-gear pull at a torque plateau, then a coast-down, as the wheel sensors and the
    ECM would report it: raw wheel torques (right sensor inverted), speeds in rad/s, noise."""
    rng = np.random.default_rng(seed)
    n = int(round(duration / h)) + 1
    t = np.arange(n) * h
    ratio = 1.950 * 3.075
    plateau = np.where(t < 4.0, 250.0 + 50.0 * np.tanh(3.0 * (t - 1.0)), -30.0)
    engine = 140.0 + 45.0 * t - 60.0 * np.clip(t - 4.0, 0.0, None)
    slip = 0.0 if lockup else engine * (0.25 + 0.05 * np.sin(1.3 * t))
    turbine = engine - slip
    output = turbine / 1.950
    wheel_sum = plateau * ratio * 0.93 + 40.0 * rng.standard_normal(n)
    values = {
        "wheelTorqueLeft": 0.5 * wheel_sum + 15.0 * rng.standard_normal(n),
        "wheelTorqueRight": -0.5 * wheel_sum + 15.0 * rng.standard_normal(n),
        "engineSpeed": engine + 0.5 * rng.standard_normal(n),
        "turbineSpeed": turbine + 0.5 * rng.standard_normal(n),
        "gearboxOutputSpeed": output + 0.2 * rng.standard_normal(n),
        "gear": np.full(n, 3, dtype=np.int32),
        "oilTemperature": 350.0 + 0.5 * t,
        "lockupClosed": np.full(n, lockup),
        "referenceTorque": plateau * 1.02 + 2.0 * rng.standard_normal(n),
    }
    return signal_array(t, values)


# fmpy's native logger proxy keeps the Python logger of the last `addLoggerProxy` call in one
# process-wide pointer, which fmpy's own default callbacks (used by `simulate_fmu` and
# `fmpy.ssp`) also go through. A Slave's logger must therefore outlive the Slave: once freed,
# any later FMU message through the proxy would call freed memory and crash the process.
_PROXIED_LOGGERS = []


class Slave:
    """An FMU2Slave with a logger that keeps every message (formatted by fmpy's native proxy
    from the variadic arguments, as a C importer would)."""

    def __init__(self, unzipped: Path, instance_name: str = "instance", guid: str | None = None):
        from ctypes import byref

        from fmpy import calloc, free, read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy

        self.md = read_model_description(str(unzipped))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str, str]] = []

        def log(_env, _name, status, category, message):
            self.messages.append((status, category.decode(), message.decode()))

        self._log = fmi2CallbackLoggerTYPE(log)
        _PROXIED_LOGGERS.append(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._log
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        self.fmu = FMU2Slave(
            guid=self.md.guid if guid is None else guid,
            unzipDirectory=str(unzipped),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )

    def instantiate(self):
        self.fmu.instantiate(callbacks=self.callbacks)
        return self

    def text(self) -> str:
        return "\n".join(m for _, _, m in self.messages)

    def set_real(self, name, value):
        self.fmu.setReal([self.vr[name]], [value])

    def get_real(self, name):
        return self.fmu.getReal([self.vr[name]])[0]

    def initialize(self, start_time=0.0, **parameters):
        self.fmu.setupExperiment(startTime=start_time)
        for name, value in parameters.items():
            self.set(name, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, name, value):
        variable = next(v for v in self.md.modelVariables if v.name == name)
        vr = [variable.valueReference]
        if variable.type == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif variable.type == "Integer":
            self.fmu.setInteger(vr, [int(value)])
        elif variable.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        else:
            self.fmu.setString(vr, [str(value)])

    def get(self, name):
        variable = next(v for v in self.md.modelVariables if v.name == name)
        vr = [variable.valueReference]
        if variable.type == "Real":
            return self.fmu.getReal(vr)[0]
        if variable.type == "Integer":
            return self.fmu.getInteger(vr)[0]
        if variable.type == "Boolean":
            return self.fmu.getBoolean(vr)[0]
        return self.fmu.getString(vr)[0]

    def free(self):
        self.fmu.freeInstance()
