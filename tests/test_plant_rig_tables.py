"""The demo vehicle's rig tables (`examples/vehicle/{gearbox_loss,oil_pump_loss,converter}.csv`,
written by `cargo xtask gen rig`) against an independent numpy implementation of the plant's
documented loss and converter laws (the module docs of `crates/plant/src/{oil,losses,
converter,rig}.rs`).

The rig reads `(1 + 2 %)·truth + 0.2 N·m + noise (σ = 0.3 N·m)`, so at every grid point the
residual `table − (1.02·truth + 0.2)` must be zero-mean noise of spread 0.3 N·m. Nothing here
comes from the Rust code: the laws are written again from their documentation."""

import math
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = ROOT / "examples" / "vehicle"
RAD_S_PER_RPM = math.pi / 30.0
OMEGA_REF = 7000.0 * RAD_S_PER_RPM


def viscosity_mm2_s(theta_degc):
    """Walther/ASTM D341 through 30 mm²/s at 40 °C and 6 mm²/s at 100 °C, clamped −30…150 °C."""
    w = lambda nu: np.log10(np.log10(nu + 0.7))
    x1, x2 = np.log10(313.15), np.log10(373.15)
    b = (w(30.0) - w(6.0)) / (x2 - x1)
    a = w(30.0) + b * x1
    t_k = np.clip(theta_degc, -30.0, 150.0) + 273.15
    return 10.0 ** (10.0 ** (a - b * np.log10(t_k))) - 0.7


def ratio(theta_degc):
    return viscosity_mm2_s(theta_degc) / viscosity_mm2_s(80.0)


def smooth_abs(x, eps=2.0):
    return np.hypot(x, eps) - eps


SLIPS = [(1.0, 0.6), (0.8, 0.5), (0.6, 0.7), (0.7, 0.5), (0.6, 0.5), (1.0, 1.0), (0.5, 0.8), (0.9, 0.6)]
MESH_SHARE = [0.035, 0.030, 0.025, 0.022, 0.020, 0.012, 0.020, 0.023]
MESH_LIGHT = [0.025, 0.025, 0.025, 0.025, 0.025, 0.010, 0.025, 0.025]


def clutch_drag(slip, theta):
    face = math.pi * (0.085**4 - 0.070**4)
    slope = 8.0 * 830.0 * viscosity_mm2_s(theta) * 1e-6 * face / (2.0 * 0.25e-3)
    sat = 1.1 * ratio(theta) ** 0.4
    return sat * np.tanh(slope * slip / sat)


def gearbox_truth(gear, theta, omega, tau):
    r = ratio(theta)
    w = np.abs(omega)
    spin = 1.3 * r**0.25 * np.tanh(w / 5.0) + 4.0 * r**0.5 * (w / OMEGA_REF) ** 1.5
    spin = spin + sum(clutch_drag(f * w, theta) for f in SLIPS[gear - 1])
    coast = np.where(tau >= 0.0, 1.0, 1.2)
    s = smooth_abs(tau)
    law = coast * MESH_SHARE[gear - 1] * s + coast * MESH_LIGHT[gear - 1] * 50.0 * np.tanh(s / 50.0)
    mesh = (1.0 + 0.25 * np.exp(-w / 50.0)) * r**-0.05 * law
    return spin + mesh


def pump_truth(theta, omega, tau):
    capacity = 0.12 * 0.0114 * 0.078 * 8.0
    p = np.minimum(6e5 + 1.3 * 1.5 * smooth_abs(tau) / capacity, 20e5)
    w = np.abs(omega)
    hydraulic = p * 14e-6 / (2.0 * math.pi * 0.85)
    drag = ratio(theta) ** 0.5 * (0.3 + 0.8 * w / OMEGA_REF)
    return np.tanh(w) * (hydraulic + drag)


def torque_ratio(sr):
    x = np.clip(sr / 0.87, 0.0, 1.0)
    return 1.0 + 1.15 * (1.0 - x) ** 1.15


def read(name):
    return np.genfromtxt(VEHICLE / name, delimiter=",", names=True)


def check_residuals(residual):
    assert abs(residual.mean()) < 4 * 0.3 / math.sqrt(residual.size), residual.mean()
    assert abs(residual.std(ddof=1) / 0.3 - 1.0) < 0.05, residual.std(ddof=1)
    assert np.abs(residual).max() < 5 * 0.3


def test_gearbox_loss_table_is_the_biased_noisy_law():
    t = read("gearbox_loss.csv")
    assert t.size == 8 * 6 * 15 * 25
    assert (t["torque_Nm"].min(), t["torque_Nm"].max()) == (-200.0, 1000.0)
    residual = np.empty(t.size)
    for gear in range(1, 9):
        sel = t["gear"] == gear
        truth = gearbox_truth(
            gear, t["oil_temperature_degC"][sel], t["speed_rpm"][sel] * RAD_S_PER_RPM, t["torque_Nm"][sel]
        )
        residual[sel] = t["loss_Nm"][sel] - (1.02 * truth + 0.2)
    check_residuals(residual)


def test_oil_pump_loss_table_is_the_biased_noisy_law():
    t = read("oil_pump_loss.csv")
    assert t.size == 8 * 6 * 15 * 25
    truth = pump_truth(t["oil_temperature_degC"], t["speed_rpm"] * RAD_S_PER_RPM, t["torque_Nm"])
    check_residuals(t["loss_Nm"] - (1.02 * truth + 0.2))


def test_converter_table_is_the_measured_inverse_torque_ratio():
    t = read("converter.csv")
    np.testing.assert_array_equal(
        t["speed_ratio"], [0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.86, 0.9, 0.95, 1.0]
    )
    # Measured at 150 N·m pump torque: pump and turbine readings (1.02·τ + 0.2) with σ = 0.3.
    sr = np.minimum(t["speed_ratio"], 0.98)
    pump = 1.02 * 150.0 + 0.2
    turbine = 1.02 * 150.0 * torque_ratio(sr) + 0.2
    biased = pump / turbine
    sigma = biased * 0.3 * np.sqrt(pump**-2 + turbine**-2)
    assert np.all(np.abs(t["factor"] - biased) < 4 * sigma), t["factor"] - biased
    assert abs(t["factor"][0] - 1 / 2.15) < 0.005
