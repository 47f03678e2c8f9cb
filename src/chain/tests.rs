use super::*;
use crate::params::LossIteration;
use crate::table::{Axis, Curve, LossMap};
use proptest::prelude::*;

fn ax(p: Vec<f64>) -> Axis {
    Axis::new(p).unwrap()
}

/// Tables linear in torque: `L_g = 0.02·τ`, `L_p = 0.01·τ`, converter `F = 0.8` (constant),
/// residual 0.
fn linear_tables() -> Tables {
    let temps = ax(vec![300.0, 360.0]);
    let speeds = ax(vec![0.0, 700.0]);
    let torques = ax(vec![-2000.0, 0.0, 2000.0]);
    Tables {
        gearbox_loss: LossMap::from_fn(
            &[1, 2, 3, 4, 5, 6, 7, 8],
            temps.clone(),
            speeds.clone(),
            torques.clone(),
            |_, _, _, t| 0.02 * t,
        )
        .unwrap(),
        oil_pump_loss: LossMap::from_fn(
            &[1, 2, 3, 4, 5, 6, 7, 8],
            temps,
            speeds,
            torques,
            |_, _, _, t| 0.01 * t,
        )
        .unwrap(),
        converter: Curve::new(vec![0.0, 1.2], vec![0.8, 0.8]).unwrap(),
        residual: Curve::constant(0.0).unwrap(),
    }
}

fn inputs(wheel: f64, a_e: f64, a_t: f64, a_o: f64, lockup: bool) -> StageInputs {
    StageInputs {
        time_s: 0.0,
        wheel_torque_nm: wheel,
        engine_speed_rad_s: 300.0,
        turbine_speed_rad_s: 240.0,
        output_speed_rad_s: 240.0 / 1.95,
        engine_acceleration_rad_s2: a_e,
        turbine_acceleration_rad_s2: a_t,
        output_acceleration_rad_s2: a_o,
        gear: 3,
        oil_temperature_k: 353.15,
        lockup_closed: lockup,
    }
}

fn exact_params() -> ChainParameters {
    ChainParameters {
        loss_iteration: LossIteration {
            max_iterations: 200,
            tolerance_nm: 1e-13,
        },
        ..Default::default()
    }
}

#[test]
fn whole_chain_hand_calculation() {
    // Defaults: i_fd = 3.075, η_fd = 0.97, i_3 = 1.95, J_o = 0.05, J_gb = 0.035,
    // J_conv = 0.12, J_e = 0.18. Tables: L_g = 0.02τ, L_p = 0.01τ, F = 0.8, Δ = 0.
    // Lock-up open, τ_w = 1500, α_o = 10, α_t = 20, α_e = 25.
    let p = exact_params();
    let o = compute_stages(
        &p,
        &linear_tables(),
        &inputs(1500.0, 25.0, 20.0, 10.0, false),
    );
    // Stage 3: 1500/(3.075·0.97) + 0.05·10 = 502.8916269 + 0.5
    let t_o = 1500.0 / (3.075 * 0.97) + 0.5;
    assert!((o.gearbox_output_nm - t_o).abs() < 1e-9);
    // Stage 4: τ = τ_o/1.95 + 0.02τ → τ = τ_o/(1.95·0.98)
    let mesh = t_o / (1.95 * 0.98);
    assert!((o.gearbox_mesh_nm - mesh).abs() < 1e-9);
    // Stage 5: + 0.035·20 = 0.7
    let t_in = mesh + 0.7;
    assert!((o.gearbox_input_nm - t_in).abs() < 1e-9);
    // Stage 6: SR = 240/300 = 0.8, F = 0.8
    assert!((o.speed_ratio - 0.8).abs() < 1e-15);
    let t_eff = 0.8 * t_in;
    assert!((o.converter_efficiency_nm - t_eff).abs() < 1e-9);
    // Stage 7: τ = τ_eff + 0.01τ → τ_eff/0.99
    let t_oil = t_eff / 0.99;
    assert!((o.oil_pump_nm - t_oil).abs() < 1e-9);
    // Stage 8: + 0.12·25 = 3
    let t_conv = t_oil + 3.0;
    assert!((o.converter_nm - t_conv).abs() < 1e-9);
    // Stages 9–10: Δ = 0, J_e·α_e = 0.18·25 = 4.5
    assert_eq!(o.variants_nm[0], o.converter_nm);
    assert_eq!(o.variants_nm[1], o.converter_nm);
    assert!((o.variants_nm[2] - (t_conv + 4.5)).abs() < 1e-9);
    assert!((o.crankshaft_torque_nm - (t_conv + 4.5)).abs() < 1e-9);
    assert!(!o.table_clamped && o.gear_supported && !o.loss_table_missing);
    assert!(o.gearbox_loss_converged);
    // Numerically: 502.89163 + 0.5 = 503.39163 → /1.911 = 263.41792 → 264.11792
    // → 211.29434 → 213.42862 → 216.42862 → 220.92862
    assert!(
        (o.crankshaft_torque_nm - 220.928_62).abs() < 1e-4,
        "{}",
        o.crankshaft_torque_nm
    );
}

#[test]
fn variants_and_switches() {
    let mut t = linear_tables();
    t.residual = Curve::constant(-4.0).unwrap();
    let x = inputs(900.0, 30.0, 0.0, 0.0, true);
    let base = compute_stages(&exact_params(), &t, &x);
    let c = base.converter_nm;
    // [1] τ_conv, [2] τ_conv − 4, [3] τ_conv + 0.18·30 = +5.4, [4] both.
    let expected = [c, c - 4.0, c + 5.4, c - 4.0 + 5.4];
    for (v, e) in base.variants_nm.iter().zip(expected) {
        assert!((v - e).abs() < 1e-12);
    }
    for (inertia, residual, idx) in [
        (false, false, 0),
        (false, true, 1),
        (true, false, 2),
        (true, true, 3),
    ] {
        let p = ChainParameters {
            compensate_engine_inertia: inertia,
            compensate_residual_loss: residual,
            ..exact_params()
        };
        assert_eq!(
            compute_stages(&p, &t, &x).crankshaft_torque_nm,
            expected[idx]
        );
    }
}

#[test]
fn neutral_and_missing_gear() {
    let t = linear_tables();
    let mut x = inputs(100.0, 0.0, 0.0, 0.0, true);
    x.gear = 0;
    let o = compute_stages(&exact_params(), &t, &x);
    assert!(!o.gear_supported && o.crankshaft_torque_nm.is_nan());
    assert!(o.gearbox_output_nm.is_finite());
    // Reverse has a ratio (1st gear's) but no loss table here: lossless, flagged.
    x.gear = -1;
    let o = compute_stages(&exact_params(), &t, &x);
    assert!(o.gear_supported && o.loss_table_missing && o.table_clamped);
    let expected = 100.0 / (3.075 * 0.97) / 5.25;
    assert!((o.gearbox_mesh_nm - expected).abs() < 1e-12);
}

#[test]
fn compare_guards_small_reference() {
    let p = ChainParameters::default();
    // e = 10.5 − 10 = 0.5, 0.5/10 = 5 % → inside the ±5 % band.
    assert_eq!(compare(&p, 10.5, 10.0), (0.5, 0.05, true));
    // |τ_ref| = 0.2 < 1 N·m: relative = 0.3/1; inside the 5 N·m floor of the band.
    let (e, r, within) = compare(&p, 0.5, 0.2);
    assert!((e - 0.3).abs() < 1e-15 && (r - 0.3).abs() < 1e-15 && within);
    let relative_only = ChainParameters {
        tolerance_absolute_nm: 0.0,
        ..ChainParameters::default()
    };
    assert!(!compare(&relative_only, 0.5, 0.2).2);
}

#[test]
fn compare_band_has_the_absolute_floor() {
    let p = ChainParameters::default();
    // 20 N·m cruise, +3 N·m (+15 %): inside max(1 N·m, 5 N·m); +5.5 N·m is not.
    assert!(compare(&p, 23.0, 20.0).2);
    assert!(!compare(&p, 25.5, 20.0).2);
    // Coasting −30 N·m read as −34: inside 5 N·m.
    assert!(compare(&p, -34.0, -30.0).2);
    // 300 N·m: the relative band, 15 N·m.
    assert!(compare(&p, 314.0, 300.0).2);
    assert!(!compare(&p, 316.0, 300.0).2);
    let bad = ChainParameters {
        tolerance_absolute_nm: -1.0,
        ..ChainParameters::default()
    };
    assert_eq!(bad.validate().unwrap_err().name, "toleranceAbsolute");
}

/// A steady 3rd-gear sample at `t` with the left wheel torque `left`.
fn steady_sample(t: f64, left: f64, reference: f64) -> RawSample {
    RawSample {
        time_s: t,
        wheel_torque_left_nm: left,
        wheel_torque_right_nm: -300.0,
        engine_speed_rad_s: 250.0,
        turbine_speed_rad_s: 250.0,
        gearbox_output_speed_rad_s: 250.0 / 1.95,
        gear: 3,
        oil_temperature_k: 353.15,
        lockup_closed: true,
        reference_torque_nm: reference,
    }
}

#[test]
fn samples_with_an_invalid_input_are_never_evaluated() {
    // 3 s at 100 Hz; the left wheel torque is NaN from 1.00 to 1.49 s, the reference +∞ at
    // 2.00 s. The gate holds everywhere else (warm, locked, 3rd gear since the start).
    let samples: Vec<RawSample> = (0..300)
        .map(|k| {
            let t = 0.01 * k as f64;
            let left = if (100..150).contains(&k) {
                f64::NAN
            } else {
                300.0
            };
            let reference = if k == 200 { f64::INFINITY } else { 150.0 };
            steady_sample(t, left, reference)
        })
        .collect();
    let p = ChainParameters::default();
    let invalid = |k: usize| (100..150).contains(&k) || k == 200;
    for mode in [FilterMode::ZeroPhase, FilterMode::Causal] {
        let out = run_offline(&p, &linear_tables(), &samples, mode).unwrap();
        for (k, o) in out.iter().enumerate() {
            assert_eq!(o.input_valid, !invalid(k), "{mode:?} sample {k}");
            if invalid(k) {
                assert!(!o.evaluation_valid, "{mode:?} sample {k}");
            }
        }
        // Valid samples are evaluated (the gate holds).
        assert!(
            out[60].evaluation_valid && out[299].evaluation_valid,
            "{mode:?}"
        );
    }
    let out = run_causal(&p, &linear_tables(), &samples).unwrap();
    for (k, o) in out.iter().enumerate() {
        assert_eq!(o.input_valid, !invalid(k), "causal sample {k}");
        assert!(!(o.evaluation_valid && invalid(k)), "causal sample {k}");
    }
    assert!(out[60].evaluation_valid && out[299].evaluation_valid);
}

proptest! {
    /// With loss tables linear in torque (no spin loss), a constant converter factor and no
    /// residual, the driving chain is linear in (wheel torque, accelerations).
    #[test]
    fn chain_is_linear_in_torque(
        w1 in 10.0f64..2000.0, w2 in 10.0f64..2000.0,
        acc1 in prop::array::uniform3(-50.0f64..50.0), acc2 in prop::array::uniform3(-50.0f64..50.0),
        a in 0.1f64..2.0, b in 0.1f64..2.0, lockup in prop::bool::ANY,
    ) {
        let p = exact_params();
        let t = linear_tables();
        // Keep the gearbox output torque positive (driving) in all three runs.
        let acc1 = acc1.map(|v| v * w1 / 2000.0);
        let acc2 = acc2.map(|v| v * w2 / 2000.0);
        let f = |w: f64, acc: [f64; 3]| compute_stages(&p, &t, &inputs(w, acc[0], acc[1], acc[2], lockup));
        let o1 = f(w1, acc1);
        let o2 = f(w2, acc2);
        let mix = [0, 1, 2].map(|i| a * acc1[i] + b * acc2[i]);
        let o = f(a * w1 + b * w2, mix);
        let pairs = [
            (o.gearbox_output_nm, o1.gearbox_output_nm, o2.gearbox_output_nm),
            (o.gearbox_input_nm, o1.gearbox_input_nm, o2.gearbox_input_nm),
            (o.oil_pump_nm, o1.oil_pump_nm, o2.oil_pump_nm),
            (o.crankshaft_torque_nm, o1.crankshaft_torque_nm, o2.crankshaft_torque_nm),
        ];
        for (mixed, x1, x2) in pairs {
            let expected = a * x1 + b * x2;
            prop_assert!((mixed - expected).abs() < 1e-9 * (1.0 + expected.abs()), "{} vs {}", mixed, expected);
        }
        prop_assert!(!o.table_clamped);
    }
}

#[test]
fn gearbox_inertia_per_gear_is_used() {
    // Same sample, gear 3 inertia 0.035 → 0.055: τ_in grows by 0.02·α_t = 0.02·40 = 0.8.
    let t = linear_tables();
    let x = inputs(900.0, 0.0, 40.0, 0.0, true);
    let base = compute_stages(&exact_params(), &t, &x);
    let mut p = exact_params();
    p.inertia.gearbox_per_gear_kgm2 = Some([0.0, 0.0, 0.055, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let per_gear = compute_stages(&p, &t, &x);
    assert!((per_gear.gearbox_input_nm - base.gearbox_input_nm - 0.8).abs() < 1e-12);
}

#[test]
fn non_finite_inputs_are_held_and_reported() {
    let sample = |oil: f64, reference: f64| RawSample {
        time_s: 0.0,
        wheel_torque_left_nm: 300.0,
        wheel_torque_right_nm: -290.0,
        engine_speed_rad_s: 250.0,
        turbine_speed_rad_s: 240.0,
        gearbox_output_speed_rad_s: 120.0,
        gear: 3,
        oil_temperature_k: oil,
        lockup_closed: true,
        reference_torque_nm: reference,
    };
    let mut held = INITIAL_HELD;
    // Finite extremes are finite: f64::MAX, the smallest subnormal, −0.
    for (oil, reference) in [(f64::MAX, 5e-324), (-0.0, -f64::MAX)] {
        let mut x = sample(oil, reference);
        assert!(inputs_finite(&x));
        assert!(hold_inputs(&mut x, &mut held));
        assert_eq!(
            (x.oil_temperature_k, x.reference_torque_nm),
            (oil, reference)
        );
    }
    let mut x = sample(350.0, 80.0);
    assert!(hold_inputs(&mut x, &mut held));
    // +∞, −∞ and NaN are replaced by the last finite value, each field by its own.
    for (oil, reference) in [
        (f64::INFINITY, 80.0),
        (350.0, f64::NEG_INFINITY),
        (f64::NAN, f64::NAN),
    ] {
        let mut x = sample(oil, reference);
        assert!(!inputs_finite(&x), "{oil} {reference}");
        assert!(!hold_inputs(&mut x, &mut held), "{oil} {reference}");
        assert_eq!((x.oil_temperature_k, x.reference_torque_nm), (350.0, 80.0));
        assert_eq!(x.wheel_torque_left_nm, 300.0);
    }
}
