"""Run `CrankshaftTorqueDVM.fmu` on a measurement log with fmpy, using a crankcheck
`vehicle.toml` for the signal nomination, the units and the FMU's parameters.

Plain Python (numpy, tomllib); copy this file next to your scripts.

    import crankcheck_fmpy as cf
    vehicle = cf.load_vehicle("examples/vehicle/vehicle.toml")
    log = cf.read_log("examples/logs/thesis_3rd_gear.csv", vehicle)
    result = fmpy.simulate_fmu(fmu, **cf.simulate_arguments(log, vehicle))

What the helper does, so that nobody writes it again (and gets a unit wrong once):
* picks the nominated column of each FMU input from `[signals]` (`column`, `unit`);
* converts to the FMU's SI units exactly as `crankcheck` does: rpm → rad/s (`x·π/30`),
  degC → K (`x + 273.15`), ms → s (`x/1000`);
* types the inputs as the FMU declares them: `gear` int32, `lockupClosed` bool, the rest float64;
* maps the vehicle's parameters and table files to the FMU's parameter names.
"""

from __future__ import annotations

import csv
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

# The DVM FMU's inputs, in its order, with the numpy type fmpy needs for each.
INPUTS = [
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

# Unit name in vehicle.toml -> (quantity, conversion to the FMU's SI unit).
UNITS = {
    "s": ("time", lambda x: x),
    "ms": ("time", lambda x: x / 1000.0),
    "N.m": ("torque", lambda x: x),
    "rpm": ("speed", lambda x: x * math.pi / 30.0),
    "rad/s": ("speed", lambda x: x),
    "degC": ("temperature", lambda x: x + 273.15),
    "K": ("temperature", lambda x: x),
    "1": ("number", lambda x: x),
}

QUANTITY = {
    "time": "time",
    "wheelTorqueLeft": "torque",
    "wheelTorqueRight": "torque",
    "referenceTorque": "torque",
    "engineSpeed": "speed",
    "turbineSpeed": "speed",
    "gearboxOutputSpeed": "speed",
    "oilTemperature": "temperature",
    "gear": "number",
    "lockupClosed": "number",
}

# vehicle.toml (section, key) -> FMU parameter, with the conversion to the FMU's unit.
PARAMETERS = [
    ("driveline", "final_drive_ratio", "finalDriveRatio", float),
    ("driveline", "final_drive_efficiency", "finalDriveEfficiency", float),
    ("inertia", "output_kgm2", "inertia.output", float),
    ("inertia", "gearbox_kgm2", "inertia.gearbox", float),
    ("inertia", "converter_kgm2", "inertia.converter", float),
    ("inertia", "engine_kgm2", "inertia.engine", float),
    ("wheel_sensors", "sign_left", "wheelSign.left", float),
    ("wheel_sensors", "sign_right", "wheelSign.right", float),
    ("wheel_sensors", "gain_left", "wheelGain.left", float),
    ("wheel_sensors", "gain_right", "wheelGain.right", float),
    ("wheel_sensors", "offset_left_Nm", "wheelOffset.left", float),
    ("wheel_sensors", "offset_right_Nm", "wheelOffset.right", float),
    ("filter", "order", "filter.order", int),
    ("filter", "cutoff_frequency_Hz", "filter.cutoffFrequency", float),
    ("loss_iteration", "max_iterations", "lossIteration.maxIterations", int),
    ("loss_iteration", "tolerance_Nm", "lossIteration.tolerance", float),
    ("comparison", "tolerance", "tolerance", float),
    ("comparison", "tolerance_absolute_Nm", "toleranceAbsolute", float),
    ("comparison", "compensate_engine_inertia", "compensateEngineInertia", bool),
    ("comparison", "compensate_residual_loss", "compensateResidualLoss", bool),
    ("gate", "gear", "gate.gear", int),
    ("gate", "oil_min_temperature_degC", "gate.minOilTemperature", lambda x: float(x) + 273.15),
]

TABLES = [
    ("gearbox_loss", "table.gearboxLoss"),
    ("oil_pump_loss", "table.oilPumpLoss"),
    ("converter", "table.converter"),
    ("residual_loss", "table.residualLoss"),
]

# Keys of vehicle.toml that the FMU has no parameter for: the FMU uses its fixed behaviour
# (documented in docs/interface.md); a value other than that default is refused.
FMU_FIXED = {
    ("gate", "settle_after_shift_s"): 0.5,
    ("gate", "require_lockup_closed"): True,
}


class VehicleError(ValueError):
    """A vehicle.toml or log the helper cannot map onto the FMU (the message names it)."""


@dataclass
class Vehicle:
    path: Path
    data: dict

    def signal(self, name: str) -> tuple[str, str]:
        """(column, unit) of a nominated input."""
        try:
            entry = self.data["signals"][name]
        except KeyError:
            raise VehicleError(f"{self.path}: [signals] has no entry for {name}") from None
        column, unit = entry.get("column"), entry.get("unit")
        if unit not in UNITS:
            raise VehicleError(f"{self.path}: signals.{name}: unknown unit {unit!r} (known: {', '.join(UNITS)})")
        if UNITS[unit][0] != QUANTITY[name]:
            raise VehicleError(
                f"{self.path}: signals.{name}: {unit!r} is a {UNITS[unit][0]} unit, expected a {QUANTITY[name]} unit"
            )
        return column, unit


def load_vehicle(path) -> Vehicle:
    path = Path(path)
    with open(path, "rb") as f:
        return Vehicle(path, tomllib.load(f))


def read_log(path, vehicle: Vehicle) -> np.ndarray:
    """The fmpy input signal of the DVM FMU: a structured array with `time` and one field per
    FMU input, in the FMU's units and types."""
    path = Path(path)
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise VehicleError(f"{path}: empty log")
    header, data = rows[0], rows[1:]
    signal = np.zeros(len(data), dtype=[("time", np.float64)] + INPUTS)
    for name, dtype in [("time", np.float64)] + INPUTS:
        column, unit = vehicle.signal(name)
        if column not in header:
            raise VehicleError(f"{path}: no column {column!r} (nominated for {name} in {vehicle.path})")
        index = header.index(column)
        to_si = UNITS[unit][1]
        values = []
        for line, row in enumerate(data, start=2):
            try:
                values.append(to_si(float(row[index])))
            except (ValueError, IndexError):
                raise VehicleError(f"{path}:{line}: column {column!r}: not a number") from None
        array = np.array(values, dtype=np.float64)
        if dtype is np.bool_:
            array = array != 0
        elif dtype is np.int32:
            array = np.rint(array).astype(np.int32)
        signal[name] = array
    return signal


def start_values(vehicle: Vehicle) -> dict:
    """The FMU's parameters from the vehicle: values, gear ratios and absolute table paths."""
    values = {}
    for section, key, name, convert in PARAMETERS:
        if key in vehicle.data.get(section, {}):
            values[name] = convert(vehicle.data[section][key])
    for i, ratio in enumerate(vehicle.data.get("driveline", {}).get("gear_ratios", []), start=1):
        values[f"gearRatio[{i}]"] = float(ratio)
    for key, name in TABLES:
        if key in vehicle.data.get("tables", {}):
            values[name] = str((vehicle.path.parent / vehicle.data["tables"][key]).resolve())
    for (section, key), fixed in FMU_FIXED.items():
        value = vehicle.data.get(section, {}).get(key, fixed)
        if value != fixed:
            raise VehicleError(f"{vehicle.path}: {section}.{key} = {value!r}: the FMU has no such parameter (fixed at {fixed!r})")
    return values


def simulate_arguments(log: np.ndarray, vehicle: Vehicle) -> dict:
    """Keyword arguments of `fmpy.simulate_fmu` that replay the log sample by sample."""
    time = log["time"]
    # The mean step, so that fmpy's points t0 + n·h land on the log's samples (a median of the
    # rounded differences would drift by n·ε); an uneven log is refused, not interpolated.
    step = float((time[-1] - time[0]) / (len(time) - 1))
    uneven = np.max(np.abs(np.diff(time) - step))
    if uneven > 1e-6 * step:
        raise VehicleError(f"the log's time steps vary by up to {uneven:.3g} s around {step:.6g} s: resample it first")
    return dict(
        start_time=float(log["time"][0]),
        stop_time=float(log["time"][-1]),
        step_size=step,
        output_interval=step,
        input=log,
        start_values=start_values(vehicle),
    )


def band(reference_nm: np.ndarray, tolerance: float, tolerance_absolute_nm: float) -> np.ndarray:
    """The verdict band: max(tolerance·|τ_ref|, toleranceAbsolute)."""
    return np.maximum(tolerance * np.abs(reference_nm), tolerance_absolute_nm)


def plateaus(time_s, reference_nm, valid, share=0.02, min_duration_s=1.0):
    """Index ranges [start, end) where the reference stays within ±share of the range's first
    value for at least min_duration_s while the evaluation is valid (as `crankcheck verify`'s
    plateaus, simplified: no floor, no merging)."""
    ranges, start = [], None
    for k in range(len(time_s)):
        inside = valid[k] and start is not None and abs(reference_nm[k] - reference_nm[start]) <= share * abs(reference_nm[start])
        if start is not None and not inside:
            if time_s[k - 1] - time_s[start] >= min_duration_s:
                ranges.append((start, k))
            start = None
        if start is None and valid[k] and abs(reference_nm[k]) > 0:
            start = k
    if start is not None and time_s[-1] - time_s[start] >= min_duration_s:
        ranges.append((start, len(time_s)))
    return ranges
