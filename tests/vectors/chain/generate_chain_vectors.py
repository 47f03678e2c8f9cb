#!/usr/bin/env python3
"""Reference outputs of the whole compensation chain, computed independently with numpy/scipy.

Run from the repository root with the project's venv (scipy 1.16.3, numpy 2.3.5):

    .venv/bin/python tests/vectors/chain/generate_chain_vectors.py

It writes, beside this script:

* ``gearbox_loss.csv``, ``oil_pump_loss.csv``, ``converter.csv``, ``residual.csv`` -- the four
  tables in the spec's CSV form (degC, rpm, N.m), from the formulas below;
* ``inputs.csv``  -- a 10 s raw log at 100 Hz (the FMU's inputs): torque plateaus, a coasting
  part, an open lock-up phase, a 3 -> 4 shift, oil warming through 70 degC, seeded noise;
* ``zero_phase.csv`` -- the offline chain: ``sosfiltfilt`` and ``numpy.gradient``;
* ``causal.csv``  -- the online chain: ``sosfilt`` from ``sosfilt_zi * x[0]`` and backward
  differences (alpha_0 = 0).

The chain here is written from the spec (section 4), not from the Rust code: the loss tables
are interpolated with ``scipy.interpolate.RegularGridInterpolator`` (queries clipped to the
axes), the 1-D tables with ``numpy.interp``, and each loss equation
``tau = b + L(tau)`` is solved exactly with ``scipy.optimize.brentq`` (the Rust chain iterates
to a tolerance of 1e-11 N.m for the comparison).

Parameters (the Rust test uses the same): the demo vehicle defaults of ``ChainParameters``
except wheel gains 1.01 (left) / 0.99 (right) and offsets 4 / -2 N.m.
Numbers are written with 17 significant digits, so they round-trip exactly.
"""

import csv
import math
import os

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import brentq
from scipy.signal import butter, sosfilt, sosfilt_zi, sosfiltfilt

HERE = os.path.dirname(os.path.abspath(__file__))
RPM = math.pi / 30.0

# Parameters (ChainParameters::default() plus the wheel calibration).
SIGN = (1.0, -1.0)
GAIN = (1.01, 0.99)
OFFSET = (4.0, -2.0)
I_FD, ETA_FD = 3.075, 0.97
RATIOS = [5.250, 3.029, 1.950, 1.457, 1.221, 1.000, 0.809, 0.673]
J_O, J_GB, J_CONV, J_E = 0.05, 0.035, 0.12, 0.18
ORDER, CUTOFF = 2, 1.0
TOL = 0.05
GATE_GEAR, GATE_OIL_K, SETTLE_S = 3, 343.15, 0.5

# Tables.
TEMPS_C = [20.0, 50.0, 80.0, 110.0]
SPEEDS_RPM = [float(r) for r in range(0, 7001, 1000)]
TORQUES = [float(q) for q in range(-600, 1201, 200)]
GEARS = list(range(1, 9))


def gearbox_loss(gear, temp_c, rpm, torque):
    cold = 1.0 + 2.0 * min(max((80.0 - temp_c) / 60.0, 0.0), 1.0)
    spin = (3.0 + 5.0 * rpm / 7000.0) * cold
    share = 0.01 if gear == 6 else 0.03
    return spin + share * abs(torque)


def pump_loss(gear, temp_c, rpm, torque):
    return 1.0 + 3.0 * rpm / 7000.0 + 0.004 * abs(torque) + 0.1 * gear


SR = [0.0, 0.5, 0.8, 0.86, 1.2]
FACTOR = [1.0 / 2.23, 1.0 / 1.56, 1.0 / 1.10, 1.0, 1.0]
RES_RPM = [800.0, 2999.0, 3001.0, 5500.0]
RES_NM = [-4.0, 3.0, -2.5, -2.0]


def fmt(v):
    return repr(float(v)) if isinstance(v, float) else str(v)


def write(name, header, rows):
    with open(os.path.join(HERE, name), "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            w.writerow([("%.17g" % v) if isinstance(v, float) else v for v in r])


def loss_rows(fn):
    return [
        [g, t, s, q, fn(g, t, s, q)]
        for g in GEARS
        for t in TEMPS_C
        for s in SPEEDS_RPM
        for q in TORQUES
    ]


def interpolators(fn):
    axes = (
        np.array(TEMPS_C) + 273.15,
        np.array(SPEEDS_RPM) * RPM,
        np.array(TORQUES),
    )
    out = {}
    for g in GEARS:
        values = np.array(
            [[[fn(g, t, s, q) for q in TORQUES] for s in SPEEDS_RPM] for t in TEMPS_C]
        )
        out[g] = (axes, RegularGridInterpolator(axes, values, method="linear"))
    return out


def lookup(interp, gear, temp_k, speed, torque):
    axes, f = interp[gear]
    q = [np.clip(x, a[0], a[-1]) for x, a in zip((temp_k, speed, torque), axes)]
    return float(f([q])[0])


def invert(base, loss):
    g = lambda tau: tau - base - loss(tau)
    return brentq(g, base - 200.0, base + 400.0, xtol=1e-14, rtol=4 * np.finfo(float).eps, maxiter=500)


def make_log():
    rng = np.random.default_rng(20140203)
    n = 1000
    t = np.arange(n) * 0.01
    gear = np.where(t < 7.0, 3, 4)
    we = 150.0 + 25.0 * t + 6.0 * np.sin(2 * np.pi * 0.7 * t) + rng.normal(0.0, 0.3, n)
    lockup = ~((t >= 2.0) & (t < 3.0))
    slip = np.where(lockup, 1.0, 0.8 + 0.05 * np.sin(2 * np.pi * 1.1 * t))
    wt = we * slip + rng.normal(0.0, 0.2, n)
    ratio = np.array([RATIOS[g - 1] for g in gear])
    wo = wt / ratio + rng.normal(0.0, 0.05, n)
    tau_w = 900.0 + 300.0 * (t > 4.0) + 40.0 * np.sin(2 * np.pi * 1.3 * t) + rng.normal(0.0, 8.0, n)
    tau_w = np.where(t > 8.5, -300.0 + rng.normal(0.0, 8.0, n), tau_w)
    left = 0.5 * tau_w / GAIN[0] + OFFSET[0]
    right = -0.5 * tau_w / GAIN[1] + OFFSET[1]
    oil = 330.0 + 3.0 * t
    ref = 220.0 + 60.0 * (t > 4.0) + rng.normal(0.0, 2.0, n)
    ref = np.where(t > 8.5, -25.0, ref)
    return t, left, right, we, wt, wo, gear, oil, lockup, ref


def chain(t, left, right, we, wt, wo, gear, oil, lockup, ref, causal, gb, pump):
    fs = 100.0
    sos = butter(ORDER, CUTOFF, btype="low", fs=fs, output="sos")
    wheel = SIGN[0] * GAIN[0] * (left - OFFSET[0]) + SIGN[1] * GAIN[1] * (right - OFFSET[1])
    if causal:
        filt = lambda x: sosfilt(sos, x, zi=sosfilt_zi(sos) * x[0])[0]
        deriv = lambda y: np.concatenate(([0.0], np.diff(y) / np.diff(t)))
    else:
        filt = lambda x: sosfiltfilt(sos, x)
        deriv = lambda y: np.gradient(y, t)
    w, e, tb, o, r = (filt(x) for x in (wheel, we, wt, wo, ref))
    ae, at, ao = deriv(e), deriv(tb), deriv(o)
    rows = []
    last_change = -math.inf
    for k in range(len(t)):
        g = int(gear[k])
        if k > 0 and gear[k] != gear[k - 1]:
            last_change = t[k]
        # Stage 3 (LossyGear).
        if w[k] >= 0.0:
            t_o = w[k] / (I_FD * ETA_FD) + J_O * ao[k]
        else:
            t_o = w[k] * ETA_FD / I_FD + J_O * ao[k]
        # Stage 4.
        mesh = invert(t_o / RATIOS[g - 1], lambda q: lookup(gb, g, oil[k], tb[k], q))
        # Stage 5.
        t_in = mesh + J_GB * at[k]
        # Stage 6.
        sr = tb[k] / e[k] if abs(e[k]) >= 1.0 else 0.0
        t_eff = t_in if lockup[k] else float(np.interp(sr, SR, FACTOR)) * t_in
        # Stage 7.
        t_oil = invert(t_eff, lambda q: lookup(pump, g, oil[k], e[k], q))
        # Stage 8.
        t_conv = t_oil + J_CONV * ae[k]
        # Stages 9, 10.
        delta = float(np.interp(e[k], np.array(RES_RPM) * RPM, RES_NM))
        inertia = J_E * ae[k]
        variants = [t_conv, t_conv + delta, t_conv + inertia, t_conv + delta + inertia]
        crank = variants[3]
        dev = crank - r[k]
        rel = dev / max(abs(r[k]), 1.0)
        valid = (
            g == GATE_GEAR and bool(lockup[k]) and oil[k] >= GATE_OIL_K and t[k] - last_change >= SETTLE_S
        )
        rows.append(
            [t[k], w[k], t_o, t_in, t_eff, t_oil, t_conv, *variants, crank, r[k], dev, rel,
             int(abs(rel) <= TOL), int(valid), ae[k]]
        )
    return rows


OUT_HEADER = [
    "time", "torque.wheelSum", "torque.gearboxOutput", "torque.gearboxInput",
    "torque.converterEfficiency", "torque.oilPump", "torque.converter",
    "crankshaftTorqueVariant[1]", "crankshaftTorqueVariant[2]", "crankshaftTorqueVariant[3]",
    "crankshaftTorqueVariant[4]", "crankshaftTorque", "referenceTorqueFiltered", "deviation",
    "relativeDeviation", "withinTolerance", "evaluationValid", "engineAcceleration",
]


def main():
    write("gearbox_loss.csv", ["gear", "oil_temperature_degC", "speed_rpm", "torque_Nm", "loss_Nm"],
          loss_rows(gearbox_loss))
    write("oil_pump_loss.csv", ["gear", "oil_temperature_degC", "speed_rpm", "torque_Nm", "loss_Nm"],
          loss_rows(pump_loss))
    write("converter.csv", ["speed_ratio", "factor"], list(zip(SR, FACTOR)))
    write("residual.csv", ["speed_rpm", "residual_Nm"], list(zip(RES_RPM, RES_NM)))
    log = make_log()
    t, left, right, we, wt, wo, gear, oil, lockup, ref = log
    write("inputs.csv",
          ["time", "wheelTorqueLeft", "wheelTorqueRight", "engineSpeed", "turbineSpeed",
           "gearboxOutputSpeed", "gear", "oilTemperature", "lockupClosed", "referenceTorque"],
          [[t[k], left[k], right[k], we[k], wt[k], wo[k], int(gear[k]), oil[k], int(lockup[k]), ref[k]]
           for k in range(len(t))])
    gb, pump = interpolators(gearbox_loss), interpolators(pump_loss)
    write("zero_phase.csv", OUT_HEADER, chain(*log, causal=False, gb=gb, pump=pump))
    write("causal.csv", OUT_HEADER, chain(*log, causal=True, gb=gb, pump=pump))


if __name__ == "__main__":
    main()
