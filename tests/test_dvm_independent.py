"""CrankshaftTorqueDVM.fmu against an independent Python implementation of the causal chain
of the chain (scipy's Butterworth design and `sosfilt` from `sosfilt_zi`, backward
differences, the stage equations, scipy's grid interpolation of the packaged tables), at two
parameter settings, with the lock-up clutch closed and open.

Nothing here comes from the Rust code: the equations are written from the specification."""

import csv
import math

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator
from scipy.signal import butter, sosfilt, sosfilt_zi

from conftest import DVM_INPUTS, Slave, drive_and_coast_signal

RAD_S_PER_RPM = math.pi / 30.0


def read_rows(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        return header, [[float(x) for x in row] for row in reader if row]


class LossMap:
    """L(θ [K], ω [rad/s], τ [N·m]) per gear, multilinear, clamped at the axis ends."""

    def __init__(self, path):
        header, rows = read_rows(path)
        assert header == ["gear", "oil_temperature_degC", "speed_rpm", "torque_Nm", "loss_Nm"], header
        data = np.array(rows)
        self.tables = {}
        for gear in np.unique(data[:, 0]).astype(int):
            d = data[data[:, 0] == gear]
            axes = [np.unique(d[:, i]) for i in (1, 2, 3)]
            values = d[:, 4].reshape([len(a) for a in axes])
            axes_si = [axes[0] + 273.15, axes[1] * RAD_S_PER_RPM, axes[2]]
            # an axis with a single point: the table does not depend on it
            keep = [i for i, a in enumerate(axes_si) if len(a) > 1]
            squeezed = values.reshape([len(axes_si[i]) for i in keep])
            interpolator = RegularGridInterpolator([axes_si[i] for i in keep], squeezed, method="linear")
            self.tables[gear] = (axes_si, keep, interpolator)

    def __call__(self, gear, theta, omega, torque):
        axes, keep, interpolator = self.tables[gear]
        x = [theta, omega, torque]
        point = [np.clip(x[i], axes[i][0], axes[i][-1]) for i in keep]
        return float(interpolator([point])[0])


def invert(base, loss, max_iterations, tol):
    """τ = base + L(τ) by the fixed-point scheme of stage 4; (τ, iterations)."""
    previous = loss(base)
    for k in range(1, max_iterations + 1):
        current = loss(base + previous)
        change = abs(current - previous)
        previous = current
        if change < tol:
            return base + current, k
    raise AssertionError("the test signal must not need the bracketed fallback")


def causal_filter(x, order, cutoff_hz, h):
    sos = butter(order, cutoff_hz, btype="low", output="sos", fs=1.0 / h)
    y, _ = sosfilt(sos, x, zi=sosfilt_zi(sos) * x[0])
    return y


def backward_difference(y, t):
    a = np.zeros_like(y)
    a[1:] = np.diff(y) / np.diff(t)
    return a


def python_chain(signal, p, resources):
    """The causal chain, stages 0–11, sample by sample."""
    gearbox_loss = LossMap(resources / "gearbox_loss.csv")
    pump_loss = LossMap(resources / "oil_pump_loss.csv")
    _, conv = read_rows(resources / "converter.csv")
    conv = np.array(conv)
    _, resid = read_rows(resources / "residual_loss.csv")
    resid = np.array(resid)
    t = signal["time"]
    h = t[1] - t[0]
    # stage 0: τ_cal = g·(τ_raw − o), τ_w = s_L·τ_L + s_R·τ_R
    cal_l = p["wheelGain.left"] * (signal["wheelTorqueLeft"] - p["wheelOffset.left"])
    cal_r = p["wheelGain.right"] * (signal["wheelTorqueRight"] - p["wheelOffset.right"])
    wheel = p["wheelSign.left"] * cal_l + p["wheelSign.right"] * cal_r
    # stage 1: the same causal Butterworth low-pass on the sum, the speeds and the reference
    f = lambda x: causal_filter(np.asarray(x, dtype=float), p["filter.order"], p["filter.cutoffFrequency"], h)
    tw, we, wt, wo, ref = (f(x) for x in (wheel, signal["engineSpeed"], signal["turbineSpeed"],
                                          signal["gearboxOutputSpeed"], signal["referenceTorque"]))
    # stage 2: backward differences of the filtered speeds
    ae, at, ao = (backward_difference(w, t) for w in (we, wt, wo))
    out = {k: np.zeros(len(t)) for k in ["crankshaftTorque", "torque.wheelSum", "torque.gearboxOutput",
                                          "torque.gearboxInput", "torque.converterEfficiency",
                                          "torque.oilPump", "torque.converter", "referenceTorqueFiltered",
                                          "deviation", "relativeDeviation", "withinTolerance",
                                          "evaluationValid", "gearboxLossIterations"]}
    for k in range(len(t)):
        gear = int(signal["gear"][k])
        theta = float(signal["oilTemperature"][k])
        lockup = bool(signal["lockupClosed"][k])
        i_fd, eta = p["finalDriveRatio"], p["finalDriveEfficiency"]
        # stage 3 (LossyGear rule)
        through = tw[k] / (i_fd * eta) if tw[k] >= 0 else tw[k] * eta / i_fd
        tau_o = through + p["inertia.output"] * ao[k]
        # stage 4: invert the gearbox loss at the turbine speed
        i_g = p[f"gearRatio[{gear}]"]
        mesh, iterations = invert(tau_o / i_g, lambda tau: gearbox_loss(gear, theta, wt[k], tau),
                                  p["lossIteration.maxIterations"], p["lossIteration.tolerance"])
        # stage 5
        tau_in = mesh + p["inertia.gearbox"] * at[k]
        # stage 6: F = 1 with the lock-up closed, else F(SR) with SR = ω_t/ω_e
        if lockup:
            tau_eff = tau_in
        else:
            sr = wt[k] / we[k] if abs(we[k]) >= 1.0 else 0.0
            tau_eff = np.interp(sr, conv[:, 0], conv[:, 1]) * tau_in
        # stage 7: invert the oil pump loss at the engine speed
        tau_oil, _ = invert(tau_eff, lambda tau: pump_loss(gear, theta, we[k], tau),
                            p["lossIteration.maxIterations"], p["lossIteration.tolerance"])
        # stage 8
        tau_conv = tau_oil + p["inertia.converter"] * ae[k]
        # stage 9 (residual over engine speed) and 10 (engine inertia), switched
        delta = np.interp(we[k], resid[:, 0] * RAD_S_PER_RPM, resid[:, 1])
        crank = tau_conv
        if p["compensateResidualLoss"]:
            crank += delta
        if p["compensateEngineInertia"]:
            crank += p["inertia.engine"] * ae[k]
        # stage 11
        deviation = crank - ref[k]
        relative = deviation / max(abs(ref[k]), 1.0)
        row = {
            "crankshaftTorque": crank, "torque.wheelSum": tw[k], "torque.gearboxOutput": tau_o,
            "torque.gearboxInput": tau_in, "torque.converterEfficiency": tau_eff,
            "torque.oilPump": tau_oil, "torque.converter": tau_conv, "referenceTorqueFiltered": ref[k],
            "deviation": deviation, "relativeDeviation": relative,
            "withinTolerance": abs(deviation) <= max(p["tolerance"] * abs(ref[k]), p["toleranceAbsolute"]),
            "evaluationValid": gear == p["gate.gear"] and lockup and theta >= p["gate.minOilTemperature"],
            "gearboxLossIterations": iterations,
        }
        for name, value in row.items():
            out[name][k] = value
    return out


DEFAULTS = {  # demo vehicle and method defaults
    "wheelSign.left": 1.0, "wheelSign.right": -1.0, "wheelGain.left": 1.0, "wheelGain.right": 1.0,
    "wheelOffset.left": 0.0, "wheelOffset.right": 0.0, "finalDriveRatio": 3.075,
    "finalDriveEfficiency": 0.97, "inertia.output": 0.05, "inertia.gearbox": 0.035,
    "inertia.converter": 0.12, "inertia.engine": 0.18, "filter.order": 2,
    "filter.cutoffFrequency": 1.0, "lossIteration.maxIterations": 5, "lossIteration.tolerance": 0.1,
    "tolerance": 0.05, "toleranceAbsolute": 5.0, "gate.gear": 3, "gate.minOilTemperature": 343.15,
    "compensateEngineInertia": True, "compensateResidualLoss": True,
    **{f"gearRatio[{i + 1}]": r for i, r in enumerate([5.250, 3.029, 1.950, 1.457, 1.221, 1.000, 0.809, 0.673])},
}

OTHER = {
    "wheelSign.left": -1.0, "wheelSign.right": 1.0, "wheelGain.left": 0.98, "wheelGain.right": 1.03,
    "wheelOffset.left": -3.0, "wheelOffset.right": 2.5, "finalDriveRatio": 3.3,
    "finalDriveEfficiency": 0.95, "gearRatio[3]": 2.05, "inertia.output": 0.4,
    "inertia.gearbox": 0.05, "inertia.converter": 0.1, "inertia.engine": 0.22,
    "filter.order": 3, "filter.cutoffFrequency": 2.0, "lossIteration.maxIterations": 8,
    "lossIteration.tolerance": 0.01, "tolerance": 0.04, "toleranceAbsolute": 2.0, "gate.minOilTemperature": 352.0,
    "compensateEngineInertia": False, "compensateResidualLoss": True,
}


def run_fmu(unzipped, signal, parameters):
    slave = Slave(unzipped).instantiate()
    slave.initialize(**parameters)
    names = ["crankshaftTorque", "torque.wheelSum", "torque.gearboxOutput", "torque.gearboxInput",
             "torque.converterEfficiency", "torque.oilPump", "torque.converter",
             "referenceTorqueFiltered", "deviation", "relativeDeviation", "withinTolerance",
             "evaluationValid", "gearboxLossIterations"]
    rows = {n: [] for n in names}
    t = signal["time"]
    for k in range(len(t)):
        for name, _ in DVM_INPUTS:
            slave.set(name, signal[name][k])
        for n in names:
            rows[n].append(slave.get(n))
        slave.fmu.doStep(currentCommunicationPoint=float(t[k]), communicationStepSize=float(t[1] - t[0]))
    slave.free()
    return {n: np.array(v, dtype=float) for n, v in rows.items()}


@pytest.mark.parametrize("lockup", [True, False], ids=["lockup-closed", "lockup-open"])
@pytest.mark.parametrize("setting", ["defaults", "other"])
def test_fmu_equals_independent_python_chain(dvm_unzipped, dvm_resources, setting, lockup):
    signal = drive_and_coast_signal(h=0.01, duration=6.0, seed=21, lockup=lockup)
    parameters = DEFAULTS if setting == "defaults" else {**DEFAULTS, **OTHER}
    # with the other setting the oil (350 K + 0.5 K/s) warms past the gate's 352 K during the run
    expected = python_chain(signal, parameters, dvm_resources)
    got = run_fmu(dvm_unzipped, signal, {} if setting == "defaults" else OTHER)
    for name, want in expected.items():
        scale = np.maximum(np.abs(want), 1.0)
        error = np.abs(got[name] - want) / scale
        worst = int(np.argmax(error))
        assert error[worst] <= 1e-9, f"{name} row {worst}: FMU {got[name][worst]!r}, Python {want[worst]!r}"
    # the comparison covers real work: torques through every stage, both gate outcomes
    assert np.ptp(got["crankshaftTorque"]) > 100.0
    assert (got["torque.gearboxInput"] != got["torque.gearboxOutput"]).all()
    if setting == "other" and lockup:
        assert got["evaluationValid"].any() and not got["evaluationValid"].all()
    if not lockup:
        assert (got["torque.converterEfficiency"] != got["torque.gearboxInput"]).any()
