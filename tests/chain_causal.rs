//! The causal chain (what `CrankshaftTorqueDVM.fmu` computes): timing, state, robustness.

use crankcheck::chain::{
    CausalChain, CausalState, ChainError, ChainOutputs, FilterMode, RawSample, StageInputs,
    StateError, Tables, compute_stages, run_causal, run_offline,
};
use crankcheck::params::{ChainParameters, FilterSpec};
use crankcheck::table::{Axis, Curve, LossMap};

const RPM: f64 = std::f64::consts::PI / 30.0;

fn tables() -> Tables {
    let ax = |p: Vec<f64>| Axis::new(p).unwrap();
    let temps = ax(vec![293.15, 353.15]);
    let speeds = ax(vec![0.0, 3000.0 * RPM, 7000.0 * RPM]);
    let torques = ax(vec![-500.0, 0.0, 500.0, 1000.0]);
    let gears = [1, 2, 3, 4, 5, 6, 7, 8];
    Tables {
        gearbox_loss: LossMap::from_fn(
            &gears,
            temps.clone(),
            speeds.clone(),
            torques.clone(),
            |_, th, w, t| (4.0 + 0.005 * w) * (1.0 + (353.15 - th) / 60.0) + 0.03 * t.abs(),
        )
        .unwrap(),
        oil_pump_loss: LossMap::from_fn(&gears, temps, speeds, torques, |_, _, w, t| {
            1.0 + 0.004 * w + 0.004 * t.abs()
        })
        .unwrap(),
        converter: Curve::new(vec![0.0, 0.5, 0.86, 1.2], vec![0.45, 0.64, 1.0, 1.0]).unwrap(),
        residual: Curve::new(vec![80.0, 320.0, 580.0], vec![-4.0, 3.0, -2.0]).unwrap(),
    }
}

/// A deterministic drive: engine speed ramps with a wobble, torque steps, a 3→4 shift at
/// 3 s, lock-up opening between 1 and 1.5 s.
fn signal(n: usize, h: f64) -> Vec<RawSample> {
    (0..n)
        .map(|k| {
            let t = k as f64 * h;
            let gear = if t < 3.0 { 3 } else { 4 };
            let we = 150.0 + 30.0 * t + 5.0 * (7.0 * t).sin();
            let wheel = 700.0 + 200.0 * (t > 2.0) as i32 as f64 + 40.0 * (13.0 * t).sin();
            RawSample {
                time_s: t,
                wheel_torque_left_nm: 0.5 * wheel + 3.0,
                wheel_torque_right_nm: -0.5 * wheel + 1.0 * (29.0 * t).cos(),
                engine_speed_rad_s: we,
                turbine_speed_rad_s: 0.97 * we,
                gearbox_output_speed_rad_s: 0.97 * we / if gear == 3 { 1.95 } else { 1.457 },
                gear,
                oil_temperature_k: 350.0 + t,
                lockup_closed: !(1.0..1.5).contains(&t),
                reference_torque_nm: 210.0 + 50.0 * (t > 2.0) as i32 as f64 + 3.0 * (5.0 * t).sin(),
            }
        })
        .collect()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a.is_nan() && b.is_nan()) || (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn assert_outputs_close(a: &ChainOutputs, b: &ChainOutputs, tol: f64, k: usize) {
    let fa = [
        a.stages.wheel_sum_nm,
        a.stages.gearbox_output_nm,
        a.stages.gearbox_input_nm,
        a.stages.converter_efficiency_nm,
        a.stages.oil_pump_nm,
        a.stages.converter_nm,
        a.stages.variants_nm[0],
        a.stages.variants_nm[1],
        a.stages.variants_nm[2],
        a.stages.variants_nm[3],
        a.stages.crankshaft_torque_nm,
        a.reference_filtered_nm,
        a.deviation_nm,
        a.relative_deviation,
        a.inputs.engine_acceleration_rad_s2,
    ];
    let fb = [
        b.stages.wheel_sum_nm,
        b.stages.gearbox_output_nm,
        b.stages.gearbox_input_nm,
        b.stages.converter_efficiency_nm,
        b.stages.oil_pump_nm,
        b.stages.converter_nm,
        b.stages.variants_nm[0],
        b.stages.variants_nm[1],
        b.stages.variants_nm[2],
        b.stages.variants_nm[3],
        b.stages.crankshaft_torque_nm,
        b.reference_filtered_nm,
        b.deviation_nm,
        b.relative_deviation,
        b.inputs.engine_acceleration_rad_s2,
    ];
    for (i, (x, y)) in fa.iter().zip(&fb).enumerate() {
        assert!(close(*x, *y, tol), "sample {k}, field {i}: {x} vs {y}");
    }
    assert_eq!(a.evaluation_valid, b.evaluation_valid, "sample {k}");
    assert_eq!(a.input_valid, b.input_valid, "sample {k}");
    assert_eq!(
        a.stages.gearbox_loss_iterations, b.stages.gearbox_loss_iterations,
        "sample {k}"
    );
}

#[test]
fn online_equals_offline_causal_filtering() {
    // Spec §5: over a whole signal the online outputs equal the offline chain run with
    // causal filtering (sosfilt) and backward differences.
    let p = ChainParameters {
        reference_delay_s: 0.03,
        ..Default::default()
    };
    let s = signal(500, 0.01);
    let online = run_causal(&p, &tables(), &s).unwrap();
    let offline = run_offline(&p, &tables(), &s, FilterMode::Causal).unwrap();
    assert_eq!(online.len(), 500);
    for (k, (a, b)) in online.iter().zip(&offline).enumerate() {
        assert_outputs_close(a, b, 1e-9, k);
    }
    // The shift at 3 s closes the gate (gear 4 is not the evaluated gear anyway) and the
    // open lock-up between 1 and 1.5 s does too.
    assert!(online[50].evaluation_valid);
    assert!(!online[120].evaluation_valid);
    assert!(!online[320].evaluation_valid);
}

#[test]
fn constant_input_gives_constant_output_from_the_first_sample() {
    let p = ChainParameters::default();
    let mut s = signal(1, 0.01)[0];
    let mut chain = CausalChain::new(p.clone(), tables()).unwrap();
    let first = chain.step(&s).unwrap();
    for k in 1..50 {
        s.time_s = k as f64 * 0.01;
        let o = chain.step(&s).unwrap();
        assert!(
            close(
                o.stages.crankshaft_torque_nm,
                first.stages.crankshaft_torque_nm,
                1e-10
            ),
            "{k}: {} vs {}, α_e {}",
            o.stages.crankshaft_torque_nm,
            first.stages.crankshaft_torque_nm,
            o.inputs.engine_acceleration_rad_s2
        );
        // Constant to rounding: the steady state reproduces the input to ~1e-14 relative,
        // which the difference quotient turns into ~1e-10 rad/s².
        assert!(o.inputs.engine_acceleration_rad_s2.abs() < 1e-7);
    }
    // And that constant is the chain on the unfiltered inputs with zero accelerations.
    let x = StageInputs {
        time_s: 0.0,
        wheel_torque_nm: s.wheel_torque_left_nm - s.wheel_torque_right_nm,
        engine_speed_rad_s: s.engine_speed_rad_s,
        turbine_speed_rad_s: s.turbine_speed_rad_s,
        output_speed_rad_s: s.gearbox_output_speed_rad_s,
        engine_acceleration_rad_s2: 0.0,
        turbine_acceleration_rad_s2: 0.0,
        output_acceleration_rad_s2: 0.0,
        gear: s.gear,
        oil_temperature_k: s.oil_temperature_k,
        lockup_closed: s.lockup_closed,
    };
    let direct = compute_stages(&p, &tables(), &x);
    assert_eq!(
        first.stages.crankshaft_torque_nm,
        direct.crankshaft_torque_nm
    );
    assert_eq!(first.reference_filtered_nm, s.reference_torque_nm);
}

#[test]
fn evaluate_does_not_commit() {
    let p = ChainParameters::default();
    let s = signal(40, 0.01);
    let mut a = CausalChain::new(p.clone(), tables()).unwrap();
    let mut b = CausalChain::new(p, tables()).unwrap();
    for (k, x) in s.iter().enumerate() {
        // `b` evaluates other inputs first, several times, then the real ones.
        let mut other = *x;
        other.wheel_torque_left_nm += 500.0;
        other.engine_speed_rad_s *= 1.3;
        b.evaluate(&other).unwrap();
        b.evaluate(&other).unwrap();
        let ob = b.evaluate(x).unwrap();
        let ob2 = b.evaluate(x).unwrap();
        assert_eq!(ob, ob2);
        b.commit().unwrap();
        let oa = a.step(x).unwrap();
        assert_eq!(oa, ob, "sample {k}");
    }
    assert_eq!(a.state(), b.state());
    assert_eq!(b.commit(), Err(ChainError::NothingToCommit));
}

#[test]
fn state_bytes_round_trip_continues_identically() {
    let p = ChainParameters {
        reference_delay_s: 0.045,
        ..Default::default()
    };
    let s = signal(300, 0.01);
    let mut whole = CausalChain::new(p.clone(), tables()).unwrap();
    let reference: Vec<_> = s.iter().map(|x| whole.step(x).unwrap()).collect();

    for split in [0, 1, 2, 150] {
        let mut first = CausalChain::new(p.clone(), tables()).unwrap();
        for x in &s[..split] {
            first.step(x).unwrap();
        }
        let bytes = first.state_bytes();
        let mut second = CausalChain::new(p.clone(), tables()).unwrap();
        second.set_state_bytes(&bytes).unwrap();
        assert_eq!(second.state(), first.state());
        for (k, x) in s.iter().enumerate().skip(split) {
            assert_eq!(
                second.step(x).unwrap(),
                reference[k],
                "split {split}, sample {k}"
            );
        }
    }
    // A clone of the state restores too (fmi2GetFMUstate / fmi2SetFMUstate).
    let mut c = CausalChain::new(p.clone(), tables()).unwrap();
    for x in &s[..100] {
        c.step(x).unwrap();
    }
    let saved: CausalState = c.state().clone();
    let ahead = c.step(&s[100]).unwrap();
    c.step(&s[101]).unwrap();
    c.set_state(saved).unwrap();
    assert_eq!(c.step(&s[100]).unwrap(), ahead);
}

#[test]
fn bad_state_bytes_are_refused() {
    let p = ChainParameters::default();
    let mut c = CausalChain::new(p.clone(), tables()).unwrap();
    for x in &signal(10, 0.01) {
        c.step(x).unwrap();
    }
    let good = c.state_bytes();
    assert!(matches!(
        CausalState::from_bytes(&good[..10]),
        Err(StateError::Length { .. })
    ));
    assert!(matches!(
        CausalState::from_bytes(&good[..good.len() - 8]),
        Err(StateError::Length { .. })
    ));
    let mut bad = good.clone();
    bad[0] = b'X';
    assert_eq!(CausalState::from_bytes(&bad), Err(StateError::Magic));
    let mut bad = good.clone();
    bad[8] = 9;
    assert!(matches!(
        CausalState::from_bytes(&bad),
        Err(StateError::Version { found: 9, .. })
    ));
    let mut longer = good.clone();
    longer.push(0);
    assert!(CausalState::from_bytes(&longer).is_err());
    // Every truncation with a consistent length field is refused without a panic.
    for cut in 20..good.len() {
        let mut t = good[..cut].to_vec();
        t[12..20].copy_from_slice(&((cut - 20) as u64).to_le_bytes());
        assert!(CausalState::from_bytes(&t).is_err(), "cut {cut}");
    }
    // A state of an order-4 chain does not fit an order-2 chain.
    let p4 = ChainParameters {
        filter: FilterSpec {
            order: 4,
            cutoff_hz: 1.0,
        },
        ..p
    };
    let mut c4 = CausalChain::new(p4, tables()).unwrap();
    for x in &signal(5, 0.01) {
        c4.step(x).unwrap();
    }
    assert_eq!(
        c.set_state_bytes(&c4.state_bytes()),
        Err(StateError::Incompatible {
            found: 2,
            expected: 1
        })
    );
}

#[test]
fn non_finite_inputs_hold_the_last_value() {
    let p = ChainParameters::default();
    let s = signal(60, 0.01);
    let mut poisoned = s.clone();
    let mut held = s.clone();
    for k in [20, 21, 40] {
        poisoned[k].engine_speed_rad_s = f64::NAN;
        poisoned[k].wheel_torque_right_nm = f64::INFINITY;
        poisoned[k].reference_torque_nm = f64::NEG_INFINITY;
        // What the chain must use instead: the last finite values.
        let last = if k == 21 { 19 } else { k - 1 };
        held[k].engine_speed_rad_s = s[last].engine_speed_rad_s;
        held[k].wheel_torque_right_nm = s[last].wheel_torque_right_nm;
        held[k].reference_torque_nm = s[last].reference_torque_nm;
    }
    let a = run_causal(&p, &tables(), &poisoned).unwrap();
    let b = run_causal(&p, &tables(), &held).unwrap();
    for k in 0..60 {
        assert_eq!(a[k].input_valid, ![20, 21, 40].contains(&k), "sample {k}");
        assert_eq!(a[k].stages, b[k].stages, "sample {k}");
        assert!(a[k].stages.crankshaft_torque_nm.is_finite());
    }
}

#[test]
fn reference_delay_shifts_by_whole_steps() {
    // D = 0.03 s at h = 0.01 s: the delayed reference is the filtered one three samples back.
    let s = signal(100, 0.01);
    let plain = run_causal(&ChainParameters::default(), &tables(), &s).unwrap();
    let p = ChainParameters {
        reference_delay_s: 0.03,
        ..Default::default()
    };
    let delayed = run_causal(&p, &tables(), &s).unwrap();
    for k in 3..100 {
        let want = plain[k - 3].reference_filtered_nm;
        assert!(
            (delayed[k].reference_filtered_nm - want).abs() < 1e-9,
            "{k}"
        );
    }
    // Before the first sample the first value is held.
    assert_eq!(
        delayed[1].reference_filtered_nm,
        plain[0].reference_filtered_nm
    );
}

#[test]
fn gear_change_closes_the_gate_for_the_settling_time() {
    // Oil warm, lock-up closed; gear 2 → 3 at 1.0 s: valid again from 1.5 s.
    let s: Vec<RawSample> = (0..300)
        .map(|k| {
            let t = k as f64 * 0.01;
            RawSample {
                time_s: t,
                wheel_torque_left_nm: 400.0,
                wheel_torque_right_nm: -400.0,
                engine_speed_rad_s: 250.0,
                turbine_speed_rad_s: 250.0,
                gearbox_output_speed_rad_s: 128.0,
                gear: if t < 0.995 { 2 } else { 3 },
                oil_temperature_k: 353.15,
                lockup_closed: true,
                reference_torque_nm: 150.0,
            }
        })
        .collect();
    let mut gp = ChainParameters::default();
    gp.gate.gear = 3;
    let o = run_causal(&gp, &tables(), &s).unwrap();
    assert!(!o[99].evaluation_valid); // gear 2
    assert!(!o[100].evaluation_valid); // the change
    assert!(!o[149].evaluation_valid); // 0.49 s after
    assert!(o[150].evaluation_valid); // 0.50 s after
    let off = run_offline(&gp, &tables(), &s, FilterMode::Causal).unwrap();
    assert!(
        o.iter()
            .zip(&off)
            .all(|(a, b)| a.evaluation_valid == b.evaluation_valid)
    );
}

#[test]
fn filter_is_designed_for_the_actual_step() {
    // The same signal sampled at 50 Hz: online with h = 0.02 equals offline at 50 Hz.
    let p = ChainParameters::default();
    let s = signal(200, 0.02);
    let online = run_causal(&p, &tables(), &s).unwrap();
    let offline = run_offline(&p, &tables(), &s, FilterMode::Causal).unwrap();
    for (k, (a, b)) in online.iter().zip(&offline).enumerate() {
        assert_outputs_close(a, b, 1e-9, k);
    }
    // Variable steps run, and a step whose Nyquist frequency is below the cutoff runs too:
    // the filter is bounded (the pre-warping is clamped), never refused.
    let p = ChainParameters {
        filter: FilterSpec {
            order: 2,
            cutoff_hz: 30.0,
        },
        ..Default::default()
    };
    let mut c = CausalChain::new(p, tables()).unwrap();
    let mut x = s[0];
    c.step(&x).unwrap();
    for (t, wheel) in [
        (0.01, 800.0),
        (0.015, 600.0),
        (0.035, 900.0),
        (0.535, 700.0),
    ] {
        // h = 0.02 s: Nyquist 25 Hz < 30 Hz; h = 0.5 s: 1 Hz.
        x.time_s = t;
        x.wheel_torque_left_nm = 0.5 * wheel;
        x.wheel_torque_right_nm = -0.5 * wheel;
        let o = c.step(&x).unwrap();
        let y = o.inputs.wheel_torque_nm;
        assert!((500.0..=1000.0).contains(&y), "t = {t}: {y}");
    }
}

#[test]
fn time_must_advance() {
    let mut c = CausalChain::new(ChainParameters::default(), tables()).unwrap();
    let mut x = signal(1, 0.01)[0];
    c.step(&x).unwrap();
    assert!(matches!(
        c.evaluate(&x),
        Err(ChainError::TimeNotAdvancing { index: 1, .. })
    ));
    x.time_s = f64::NAN;
    assert!(matches!(
        c.evaluate(&x),
        Err(ChainError::TimeNotFinite { .. })
    ));
}

#[test]
fn bad_parameters_fail_construction_naming_the_parameter() {
    let p = ChainParameters {
        final_drive_ratio: -3.0,
        ..Default::default()
    };
    let e = CausalChain::new(p, tables()).unwrap_err();
    assert!(e.to_string().contains("finalDriveRatio"), "{e}");
    let p = ChainParameters {
        filter: FilterSpec {
            order: 0,
            cutoff_hz: 1.0,
        },
        ..Default::default()
    };
    assert!(
        CausalChain::new(p, tables())
            .unwrap_err()
            .to_string()
            .contains("filter.order")
    );
}

#[test]
fn chain_can_move_between_threads() {
    fn assert_send_sync_clone<T: Send + Sync + Clone>() {}
    assert_send_sync_clone::<CausalChain>();
    assert_send_sync_clone::<CausalState>();
    // Two instances side by side on two threads give the same result as one alone.
    let s = signal(200, 0.01);
    let p = ChainParameters::default();
    let alone = run_causal(&p, &tables(), &s).unwrap();
    let handles: Vec<_> = (0..2)
        .map(|_| {
            let (p, s) = (p.clone(), s.clone());
            std::thread::spawn(move || run_causal(&p, &tables(), &s).unwrap())
        })
        .collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), alone);
    }
}

#[test]
fn neutral_does_not_poison_the_memories() {
    // Gear 0 (no ratio) for 0.2 s: the torques are NaN there, and finite again afterwards,
    // equal to a run that never saw neutral (the memories hold inputs, not results).
    let s = signal(100, 0.01);
    let mut neutral = s.clone();
    for x in &mut neutral[30..50] {
        x.gear = 0;
    }
    let a = run_causal(&ChainParameters::default(), &tables(), &neutral).unwrap();
    let b = run_causal(&ChainParameters::default(), &tables(), &s).unwrap();
    assert!(a[40].stages.crankshaft_torque_nm.is_nan() && !a[40].stages.gear_supported);
    assert!(!a[40].evaluation_valid && !a[40].within_tolerance);
    for k in 50..100 {
        assert_eq!(a[k].stages, b[k].stages, "{k}");
    }
}

#[test]
fn offline_refuses_bad_signals() {
    let p = ChainParameters::default();
    let s = signal(5, 0.01);
    // Zero-phase filtering needs more samples than its pad length (9 for order 2).
    let e = run_offline(&p, &tables(), &s, FilterMode::ZeroPhase).unwrap_err();
    assert!(e.to_string().contains("too short"), "{e}");
    let mut s = signal(50, 0.01);
    s[20].time_s = s[19].time_s;
    assert!(matches!(
        run_offline(&p, &tables(), &s, FilterMode::ZeroPhase),
        Err(ChainError::TimeNotAdvancing { index: 20, .. })
    ));
    assert_eq!(
        run_offline(&p, &tables(), &[], FilterMode::Causal),
        Err(ChainError::EmptySignal)
    );
}

/// Far from t = 0 the times `t_0 + k·h` jitter by an ulp of `t` (1.2e-10 s at 10⁶ s, a
/// relative 1.2e-8 of a 10 ms step, above `STEP_REUSE_TOLERANCE`): the filters keep the design
/// of the first step instead of being redesigned on almost every sample. A step that really
/// changes (10 ms → 20 ms) still redesigns.
#[test]
fn time_rounding_far_from_zero_keeps_the_filter_design() {
    let t0 = 1.0e6;
    let h = 0.01;
    let mut chain = CausalChain::new(ChainParameters::default(), tables()).unwrap();
    let base = signal(1, h)[0];
    let mut first_design = None;
    let mut jittered = 0;
    for k in 0..2000 {
        let mut s = base;
        s.time_s = t0 + k as f64 * h;
        if k >= 2 {
            let step = s.time_s - (t0 + (k - 1) as f64 * h);
            let designed: f64 = first_design.unwrap();
            if (step - designed).abs() > 1e-9 * designed {
                jittered += 1;
            }
        }
        chain.step(&s).unwrap();
        if k == 1 {
            first_design = Some(chain.state().design_step_s());
        }
        if k >= 1 {
            assert_eq!(
                chain.state().design_step_s(),
                first_design.unwrap(),
                "redesigned at sample {k}"
            );
        }
    }
    // The jitter is really there (the relative tolerance alone would redesign) …
    assert!(jittered > 100, "only {jittered} steps jitter beyond 1e-9");
    // … and the design stays the first step's.
    assert_eq!(chain.state().design_step_s(), first_design.unwrap());
    let last = t0 + 1999.0 * h;
    let mut s = base;
    s.time_s = last + 2.0 * h;
    chain.step(&s).unwrap();
    let redesigned = chain.state().design_step_s();
    assert!((redesigned - 2.0 * h).abs() < 1e-9, "{redesigned}");
}

/// The regression of a communication step change: with constant inputs, one step of 5 ms
/// after 10 ms steps, one of 1 µs and one of 2 s (far beyond the 1 Hz filter's Nyquist
/// limit) leave every output where it was.
#[test]
fn constant_inputs_stay_constant_across_step_changes() {
    let s0 = signal(1, 0.01)[0];
    let mut chain = CausalChain::new(ChainParameters::default(), tables()).unwrap();
    let first = chain.step(&s0).unwrap();
    assert!(first.stages.crankshaft_torque_nm > 50.0);
    let steps = [0.01; 40]
        .into_iter()
        .chain([0.005])
        .chain([0.01; 40])
        .chain([1e-6])
        .chain([0.01; 10])
        .chain([2.0])
        .chain([0.01; 10]);
    let mut t = 0.0;
    for (k, h) in steps.enumerate() {
        t += h;
        let o = chain.step(&RawSample { time_s: t, ..s0 }).unwrap();
        let torque_off = (o.stages.crankshaft_torque_nm - first.stages.crankshaft_torque_nm).abs();
        assert!(
            torque_off <= 1e-9,
            "step {k} (h = {h} s): {torque_off} N·m off"
        );
        assert_eq!(o.inputs.engine_acceleration_rad_s2, 0.0, "step {k}");
        assert_eq!(o.reference_filtered_nm, s0.reference_torque_nm, "step {k}");
    }
}

proptest::proptest! {
    /// Constant inputs give constant outputs to 1e-9 N·m over any sequence of steps from
    /// 1 µs to 100 s, any filter order and cutoff.
    #[test]
    fn constant_inputs_give_constant_outputs_over_any_steps(
        order in 1usize..=6,
        cutoff_hz in 0.2f64..20.0,
        k in 0usize..500,
        log_steps in proptest::collection::vec(-6.0f64..2.0, 1..40),
    ) {
        let p = ChainParameters {
            filter: FilterSpec { order, cutoff_hz },
            ..Default::default()
        };
        let s0 = signal(500, 0.01)[k];
        let mut chain = CausalChain::new(p, tables()).unwrap();
        let first = chain.step(&s0).unwrap();
        let mut t = s0.time_s;
        for e in log_steps {
            t += 10f64.powf(e);
            let o = chain.step(&RawSample { time_s: t, ..s0 }).unwrap();
            let off = |a: f64, b: f64| (a - b).abs() <= 1e-9 || (a.is_nan() && b.is_nan());
            let (a, b) = (&o.stages, &first.stages);
            proptest::prop_assert!(off(a.crankshaft_torque_nm, b.crankshaft_torque_nm));
            proptest::prop_assert!(off(a.gearbox_input_nm, b.gearbox_input_nm));
            proptest::prop_assert!(off(a.converter_nm, b.converter_nm));
            proptest::prop_assert!(off(o.reference_filtered_nm, first.reference_filtered_nm));
            proptest::prop_assert!(off(o.deviation_nm, first.deviation_nm));
        }
    }
}

/// The chain under a seeded sequence of steps from 1 µs to 2 s against the independent
/// numpy/scipy filter (`tests/vectors/generate_step_filter_vectors.py`): the reference
/// torque's filtered value (no delay) and the engine acceleration, the backward difference
/// of the filtered engine speed, for the default filter (order 2, 1 Hz).
#[test]
fn random_steps_match_the_scipy_step_filter_reference() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/vectors/step_filter.csv");
    let mut reader = csv::Reader::from_path(path).unwrap();
    let headers = reader.headers().unwrap().clone();
    let column = |name: &str| headers.iter().position(|h| h == name).unwrap();
    let (ct, cx, cy, cd) = (
        column("t"),
        column("x"),
        column("y_o2_fc1"),
        column("dydt_o2_fc1"),
    );
    let rows: Vec<[f64; 4]> = reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            [ct, cx, cy, cd].map(|c| r[c].parse().unwrap())
        })
        .collect();
    let base = signal(1, 0.01)[0];
    let mut chain = CausalChain::new(ChainParameters::default(), tables()).unwrap();
    let y_scale = rows.iter().map(|r| r[2].abs()).fold(0.0, f64::max);
    let d_scale = rows.iter().map(|r| r[3].abs()).fold(0.0, f64::max);
    let mut changes = 0;
    for (k, [t, x, y, dydt]) in rows.iter().copied().enumerate() {
        let o = chain
            .step(&RawSample {
                time_s: t,
                engine_speed_rad_s: x,
                reference_torque_nm: x,
                ..base
            })
            .unwrap();
        if k >= 2 && rows[k][0] - rows[k - 1][0] != rows[k - 1][0] - rows[k - 2][0] {
            changes += 1;
        }
        let ey = (o.reference_filtered_nm - y).abs();
        let ed = (o.inputs.engine_acceleration_rad_s2 - dydt).abs();
        assert!(
            ey <= 1e-9 * y_scale,
            "sample {k}: filtered {} vs {y}",
            o.reference_filtered_nm
        );
        assert_eq!(
            o.inputs.engine_speed_rad_s, o.reference_filtered_nm,
            "sample {k}"
        );
        // Values that agree to ε give difference quotients that agree to 2ε/h.
        let h = if k > 0 { t - rows[k - 1][0] } else { 1.0 };
        assert!(
            ed <= 2e-9 * y_scale / h + 1e-9 * d_scale,
            "sample {k}: α {} vs {dydt}",
            o.inputs.engine_acceleration_rad_s2
        );
    }
    assert!(changes > 100, "the steps change {changes} times");
}

/// `commit_at` with the importer's time leaves the memories exactly as evaluating and
/// committing at that time: for the rounding of a run of equal steps (time replaced) and for
/// a time whose step differs (evaluated again).
#[test]
fn commit_at_another_time_equals_evaluating_there() {
    let s = signal(60, 0.01);
    let run = |times: &dyn Fn(usize) -> (f64, f64)| {
        let mut chain = CausalChain::new(ChainParameters::default(), tables()).unwrap();
        for (k, x) in s.iter().enumerate() {
            let (shown, committed) = times(k);
            chain
                .evaluate(&RawSample {
                    time_s: shown,
                    ..*x
                })
                .unwrap();
            chain.commit_at(committed).unwrap();
        }
        chain.state_bytes()
    };
    let grid = |k: usize| k as f64 * 0.01;
    let direct = run(&|k| (grid(k), grid(k)));
    // Shown at the running sum, committed at the grid (they differ in the last bit).
    let sum: Vec<f64> = (0..60)
        .map(|k| if k == 0 { 0.0 } else { grid(k - 1) + 0.01 })
        .collect();
    assert!((1..60).filter(|&k| sum[k] != grid(k)).count() > 5);
    assert_eq!(run(&|k| (sum[k], grid(k))), direct);
    // Shown 1e-10 s late (another step, evaluated again), committed at the grid.
    assert_eq!(run(&|k| (grid(k) + 1e-10, grid(k))), direct);
    let mut chain = CausalChain::new(ChainParameters::default(), tables()).unwrap();
    assert_eq!(chain.commit_at(0.0), Err(ChainError::NothingToCommit));
}
