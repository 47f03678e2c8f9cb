//! Round trip: a crankshaft torque pushed *forward* through the driveline (written out here,
//! independently of the chain) and run back through the chain is recovered.
//!
//! Forward, from the crankshaft to the wheel sensors, with known accelerations:
//! ```text
//! τ_unc  = τ_crank − J_e·α_e                 (engine inertia)
//! τ_conv = τ_unc − Δ(ω_e)                    (residual)
//! τ_oil  = τ_conv − J_conv·α_e               (converter inertia)
//! τ_eff  = τ_oil − L_p(ω_e, τ_oil)           (pump loss at the pump input torque)
//! τ_in   = τ_eff / F(SR)   (F = 1 locked)    (converter)
//! τ_mesh = τ_in − J_gb·α_t                   (gearbox inertia)
//! τ_o    = (τ_mesh − L_g(ω_t, τ_mesh))·i_g   (gearbox loss at the mesh torque, ratio)
//! τ_fd   = τ_o − J_o·α_o                     (output inertia)
//! τ_w    = τ_fd·i_fd·η (τ_fd ≥ 0), τ_fd·i_fd/η (τ_fd < 0)   (LossyGear)
//! ```

use crankcheck::chain::{StageInputs, Tables, compute_stages};
use crankcheck::params::{ChainParameters, LossIteration};
use crankcheck::table::{Axis, Curve, LossMap};

const RPM: f64 = std::f64::consts::PI / 30.0;

fn ax(p: Vec<f64>) -> Axis {
    Axis::new(p).unwrap()
}

/// Nominal tables from formulas of the demo vehicle's kind.
fn tables() -> Tables {
    let temps = ax(vec![293.15, 323.15, 353.15, 383.15]);
    let speeds = ax((0..=7).map(|i| f64::from(i) * 1000.0 * RPM).collect());
    let torques = ax((-4..=8).map(|i| f64::from(i) * 100.0).collect());
    let gears = [1, 2, 3, 4, 5, 6, 7, 8];
    // Spin loss 3–8 N·m, larger when cold, plus 3 % of |τ| (1 % in direct gear 6).
    let gearbox = LossMap::from_fn(
        &gears,
        temps.clone(),
        speeds.clone(),
        torques.clone(),
        |g, th, w, t| {
            let cold = 1.0 + 2.0 * ((353.15 - th) / 60.0).clamp(0.0, 1.0);
            let spin = (3.0 + 5.0 * w / (7000.0 * RPM)) * cold;
            let share = if g == 6 { 0.01 } else { 0.03 };
            spin + share * t.abs()
        },
    )
    .unwrap();
    let pump = LossMap::from_fn(&gears, temps, speeds, torques, |_, _, w, t| {
        1.0 + 3.0 * w / (7000.0 * RPM) + 0.004 * t.abs()
    })
    .unwrap();
    // F = 1/TR: TR 2.23 at SR 0, 1.56 at 0.5, 1.10 at 0.8, 1.0 from 0.86.
    let converter = Curve::new(
        vec![0.0, 0.5, 0.8, 0.86, 1.2],
        vec![1.0 / 2.23, 1.0 / 1.56, 1.0 / 1.10, 1.0, 1.0],
    )
    .unwrap();
    let residual = Curve::new(
        vec![800.0 * RPM, 2999.0 * RPM, 3001.0 * RPM, 5500.0 * RPM],
        vec![-4.0, 3.0, -2.5, -2.0],
    )
    .unwrap();
    Tables {
        gearbox_loss: gearbox,
        oil_pump_loss: pump,
        converter,
        residual,
    }
}

struct Case {
    crank_nm: f64,
    gear: i32,
    engine_rpm: f64,
    lockup: bool,
    speed_ratio: f64,
    alpha_e: f64,
}

/// Returns the stage inputs and the forward intermediates (τ_conv, τ_oil, τ_in, τ_o).
fn forward(p: &ChainParameters, t: &Tables, c: &Case) -> (StageInputs, [f64; 4]) {
    let theta = 340.0;
    let w_e = c.engine_rpm * RPM;
    let sr = if c.lockup { 1.0 } else { c.speed_ratio };
    let w_t = sr * w_e;
    let i_g = p.gear_ratio(c.gear).unwrap();
    let w_o = w_t / i_g;
    // Kinematics: turbine and output accelerate with the engine (converter slip constant).
    let a_e = c.alpha_e;
    let a_t = sr * a_e;
    let a_o = a_t / i_g;
    let j = &p.inertia;

    let tau_unc = c.crank_nm - j.engine_kgm2 * a_e;
    let tau_conv = tau_unc - t.residual.lookup(w_e).value;
    let tau_oil = tau_conv - j.converter_kgm2 * a_e;
    let tau_eff = tau_oil
        - t.oil_pump_loss
            .lookup(c.gear, theta, w_e, tau_oil)
            .unwrap()
            .value;
    let factor = if c.lockup {
        1.0
    } else {
        t.converter.lookup(sr).value
    };
    let tau_in = tau_eff / factor;
    let tau_mesh = tau_in - j.gearbox_kgm2 * a_t;
    let tau_o = (tau_mesh
        - t.gearbox_loss
            .lookup(c.gear, theta, w_t, tau_mesh)
            .unwrap()
            .value)
        * i_g;
    let tau_fd = tau_o - j.output_kgm2 * a_o;
    let (i_fd, eta) = (p.final_drive_ratio, p.final_drive_efficiency);
    let tau_w = if tau_fd >= 0.0 {
        tau_fd * i_fd * eta
    } else {
        tau_fd * i_fd / eta
    };
    let inputs = StageInputs {
        time_s: 0.0,
        wheel_torque_nm: tau_w,
        engine_speed_rad_s: w_e,
        turbine_speed_rad_s: w_t,
        output_speed_rad_s: w_o,
        engine_acceleration_rad_s2: a_e,
        turbine_acceleration_rad_s2: a_t,
        output_acceleration_rad_s2: a_o,
        gear: c.gear,
        oil_temperature_k: theta,
        lockup_closed: c.lockup,
    };
    (inputs, [tau_conv, tau_oil, tau_in, tau_o])
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    for (crank_nm, gear, engine_rpm, alpha_e) in [
        (250.0, 3, 2500.0, 40.0),
        (300.0, 3, 3200.0, 35.0),
        (350.0, 3, 4000.0, 30.0),
        (120.0, 2, 1800.0, -15.0),
        (60.0, 6, 1500.0, 5.0),
        (-30.0, 3, 5000.0, -60.0),
        (-12.0, 4, 1200.0, -20.0),
    ] {
        v.push(Case {
            crank_nm,
            gear,
            engine_rpm,
            lockup: true,
            speed_ratio: 1.0,
            alpha_e,
        });
        v.push(Case {
            crank_nm,
            gear,
            engine_rpm,
            lockup: false,
            speed_ratio: 0.65,
            alpha_e,
        });
    }
    v
}

fn check(max_iterations: u32, expect_fallback: bool) {
    let p = ChainParameters {
        loss_iteration: LossIteration {
            max_iterations,
            tolerance_nm: 1e-9,
        },
        ..ChainParameters::default()
    };
    let t = tables();
    for c in cases() {
        let (inputs, [conv, oil, t_in, t_o]) = forward(&p, &t, &c);
        let o = compute_stages(&p, &t, &inputs);
        assert!(!o.table_clamped, "case {} N·m clamped", c.crank_nm);
        assert_eq!(o.gearbox_loss_fallback, expect_fallback);
        assert!(
            (o.gearbox_output_nm - t_o).abs() < 1e-9,
            "τ_o {} vs {}",
            o.gearbox_output_nm,
            t_o
        );
        assert!(
            (o.gearbox_input_nm - t_in).abs() < 1e-6,
            "τ_in {} vs {}",
            o.gearbox_input_nm,
            t_in
        );
        assert!((o.oil_pump_nm - oil).abs() < 1e-6);
        assert!((o.converter_nm - conv).abs() < 1e-6);
        let err = o.crankshaft_torque_nm - c.crank_nm;
        assert!(
            err.abs() < 1e-6,
            "crank {} N·m (gear {}, lock-up {}): recovered {} ({err:e})",
            c.crank_nm,
            c.gear,
            c.lockup,
            o.crankshaft_torque_nm
        );
    }
}

#[test]
fn round_trip_recovers_crankshaft_torque() {
    check(50, false);
}

#[test]
fn round_trip_through_the_bracketed_fallback() {
    // Two fixed-point iterations cannot reach 1e-9 N·m with a 3 % slope: the fallback solves.
    check(2, true);
}
