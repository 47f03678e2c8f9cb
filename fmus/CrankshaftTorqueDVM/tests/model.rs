//! The DVM model through the layer's safe trait (the C ABI is tested from Python through
//! fmpy): the outputs against `crankcheck::chain::run_causal`, parameters, NaN inputs,
//! states, and the variable table against the spec's demo-vehicle values.

mod common;

use crankcheck::chain::{RawSample, Tables, run_causal};
use crankcheck::params::ChainParameters;
use crankcheck::table::csv::{parse_converter, parse_loss_map, parse_residual};
use crankcheck_fmi2_export::{InstantiateContext, Logger, Model, ModelError, Start, StepOutcome};
use crankshaft_torque_dvm::Dvm;
use crankshaft_torque_dvm::variables as v;

fn tables() -> Tables {
    Tables {
        gearbox_loss: parse_loss_map("g", &common::loss_map(3.0, 1.0, 0.03)).unwrap(),
        oil_pump_loss: parse_loss_map("p", &common::loss_map(1.0, 0.5, 0.002)).unwrap(),
        converter: parse_converter("c", common::CONVERTER).unwrap(),
        residual: parse_residual("r", common::RESIDUAL).unwrap(),
    }
}

fn signal(n: usize, h: f64) -> Vec<RawSample> {
    (0..n)
        .map(|k| {
            let t = k as f64 * h;
            RawSample {
                time_s: t,
                wheel_torque_left_nm: 500.0 + 80.0 * (3.0 * t).sin(),
                wheel_torque_right_nm: -(480.0 + 60.0 * (2.0 * t).cos()),
                engine_speed_rad_s: 200.0 + 30.0 * t,
                turbine_speed_rad_s: 199.0 + 30.0 * t,
                gearbox_output_speed_rad_s: (199.0 + 30.0 * t) / 1.95,
                gear: if t < 1.0 { 3 } else { 4 },
                oil_temperature_k: 350.0,
                lockup_closed: k % 50 != 7,
                reference_torque_nm: 260.0 + 10.0 * t.sin(),
            }
        })
        .collect()
}

struct Fixture {
    _dir: tempfile::TempDir,
    dvm: Dvm,
    log: Logger,
}

fn fixture() -> Fixture {
    let dir = tempfile::tempdir().unwrap();
    common::write_tables(dir.path());
    let log = Logger::memory("test");
    let context = InstantiateContext {
        instance_name: "test",
        resources: Some(dir.path()),
        visible: false,
    };
    let dvm = Dvm::instantiate(&context, &log).unwrap();
    Fixture {
        _dir: dir,
        dvm,
        log,
    }
}

fn set_inputs(f: &mut Fixture, s: &RawSample) {
    let reals = [
        s.wheel_torque_left_nm,
        s.wheel_torque_right_nm,
        s.engine_speed_rad_s,
        s.turbine_speed_rad_s,
        s.gearbox_output_speed_rad_s,
        s.oil_temperature_k,
        s.reference_torque_nm,
    ];
    for (i, x) in reals.iter().enumerate() {
        f.dvm
            .set_real(v::WHEEL_TORQUE_LEFT + i as u32, *x, &f.log)
            .unwrap();
    }
    f.dvm.set_integer(v::GEAR, s.gear, &f.log).unwrap();
    f.dvm
        .set_boolean(v::LOCKUP_CLOSED, s.lockup_closed, &f.log)
        .unwrap();
}

/// Runs the model over the signal the way an importer does (set, get, step) and returns
/// `crankshaftTorque`, `referenceTorqueFiltered` and `torque.gearboxInput` per sample.
fn run(f: &mut Fixture, samples: &[RawSample], h: f64) -> Vec<[f64; 3]> {
    f.dvm.setup_experiment(0.0, None, None).unwrap();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    samples
        .iter()
        .map(|s| {
            set_inputs(f, s);
            let out = [
                f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap(),
                f.dvm.get_real(v::REFERENCE_TORQUE_FILTERED).unwrap(),
                f.dvm.get_real(v::TORQUE_GEARBOX_INPUT).unwrap(),
            ];
            assert_eq!(
                f.dvm.do_step(s.time_s, h, &f.log),
                Ok(StepOutcome::Complete)
            );
            out
        })
        .collect()
}

/// `got` ([`run`]'s three outputs per sample) is, bit for bit, what `run_causal` gives for
/// `samples` with the default parameters.
fn assert_equals_run_causal(got: &[[f64; 3]], samples: &[RawSample]) {
    let expected = run_causal(&ChainParameters::default(), &tables(), samples).unwrap();
    assert_eq!(got.len(), expected.len());
    for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
        let want = [
            e.stages.crankshaft_torque_nm,
            e.reference_filtered_nm,
            e.stages.gearbox_input_nm,
        ];
        assert_eq!(
            g.map(f64::to_bits),
            want.map(f64::to_bits),
            "sample {k}: {g:?} vs {want:?}"
        );
    }
}

#[test]
fn outputs_equal_the_causal_chain_bit_for_bit() {
    // The importer's points are on the grid t_k = k·h (as fmpy and `crankcheck cosim` compute
    // them); the outputs read before fmi2DoStep(t_k) are bit for bit those of sample k at t_k.
    let h = 0.01;
    let samples = signal(300, h);
    let mut f = fixture();
    let got = run(&mut f, &samples, h);
    // The grid differs from the running sum t_(k-1) + h (the FMU's own time) on some steps,
    // so committing at the importer's time is put to the test.
    let sums_differ = (1..samples.len())
        .filter(|&k| (samples[k - 1].time_s + h).to_bits() != samples[k].time_s.to_bits())
        .count();
    assert!(sums_differ > 10, "{sums_differ}");
    assert_equals_run_causal(&got, &samples);
}

#[test]
fn an_importer_that_sums_its_steps_is_followed_too() {
    // Communication points t_k = t_(k-1) + h: the outputs read before each step are those
    // of the causal chain run on exactly these times.
    let h = 0.01;
    let mut samples = signal(300, h);
    for k in 1..samples.len() {
        samples[k].time_s = samples[k - 1].time_s + h;
    }
    let mut f = fixture();
    let got = run(&mut f, &samples, h);
    assert_equals_run_causal(&got, &samples);
}

#[test]
fn parameters_reach_the_chain() {
    let h = 0.01;
    let samples = signal(100, h);
    let mut f = fixture();
    f.dvm.set_real(v::FINAL_DRIVE_RATIO, 4.0, &f.log).unwrap();
    f.dvm.set_integer(v::FILTER_ORDER, 4, &f.log).unwrap();
    f.dvm
        .set_boolean(v::COMPENSATE_ENGINE_INERTIA, false, &f.log)
        .unwrap();
    let got = run(&mut f, &samples, h);
    let mut params = ChainParameters {
        final_drive_ratio: 4.0,
        compensate_engine_inertia: false,
        ..ChainParameters::default()
    };
    params.filter.order = 4;
    let expected = run_causal(&params, &tables(), &samples).unwrap();
    let default = run_causal(&ChainParameters::default(), &tables(), &samples).unwrap();
    assert_eq!(got[99][0], expected[99].stages.crankshaft_torque_nm);
    assert_ne!(got[99][0], default[99].stages.crankshaft_torque_nm);
}

#[test]
fn bad_parameters_fail_exit_initialization_naming_them() {
    type Setter = fn(&mut Fixture);
    let cases: [(&str, Setter); 8] = [
        ("finalDriveRatio", |f| {
            f.dvm.set_real(v::FINAL_DRIVE_RATIO, 0.0, &f.log).unwrap()
        }),
        ("filter.order", |f| {
            f.dvm.set_integer(v::FILTER_ORDER, 0, &f.log).unwrap()
        }),
        ("gearRatio[3]", |f| {
            f.dvm.set_real(v::GEAR_RATIO_1 + 2, -1.0, &f.log).unwrap()
        }),
        ("table.converter", |f| {
            f.dvm
                .set_string(v::TABLE_CONVERTER, "missing.csv", &f.log)
                .unwrap()
        }),
        // The command line's limits (`ChainParameters::validate`).
        ("gate.gear", |f| {
            f.dvm.set_integer(v::GATE_GEAR, 0, &f.log).unwrap()
        }),
        ("gate.gear", |f| {
            f.dvm.set_integer(v::GATE_GEAR, 99, &f.log).unwrap()
        }),
        ("gate.gear", |f| {
            f.dvm.set_integer(v::GATE_GEAR, -5, &f.log).unwrap()
        }),
        ("lossIteration.maxIterations", |f| {
            f.dvm
                .set_integer(v::LOSS_MAX_ITERATIONS, i32::MAX, &f.log)
                .unwrap()
        }),
    ];
    for (name, set) in cases {
        let mut f = fixture();
        set(&mut f);
        let error = f.dvm.exit_initialization_mode(&f.log).unwrap_err();
        assert!(
            matches!(&error, ModelError::Parameter { name: n, .. } if n == name),
            "{name}: {error}"
        );
    }
    // The message names the expected range and the actual value.
    let mut f = fixture();
    f.dvm.set_integer(v::GATE_GEAR, 99, &f.log).unwrap();
    let text = f
        .dvm
        .exit_initialization_mode(&f.log)
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("gate.gear = 99: expected a forward gear 1 to 8 or -1 (reverse)"),
        "{text}"
    );
    let mut f = fixture();
    f.dvm
        .set_integer(v::LOSS_MAX_ITERATIONS, i32::MAX, &f.log)
        .unwrap();
    let text = f
        .dvm
        .exit_initialization_mode(&f.log)
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("lossIteration.maxIterations = 2147483647: expected an integer 1 to 1000"),
        "{text}"
    );
}

#[test]
fn a_nan_input_is_held_flagged_and_logged_once() {
    let h = 0.01;
    let samples = signal(20, h);
    let mut f = fixture();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    for (k, s) in samples.iter().enumerate() {
        set_inputs(&mut f, s);
        if k == 10 || k == 11 {
            f.dvm.set_real(v::ENGINE_SPEED, f64::NAN, &f.log).unwrap();
        }
        let valid = f.dvm.get_boolean(v::INPUT_VALID).unwrap();
        assert_eq!(valid, !(k == 10 || k == 11), "sample {k}");
        assert!(
            f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap().is_finite(),
            "sample {k}"
        );
        f.dvm.do_step(s.time_s, h, &f.log).unwrap();
    }
    let warnings = f
        .log
        .messages()
        .iter()
        .filter(|(_, m)| m.contains("not finite"))
        .count();
    assert_eq!(warnings, 1);
}

#[test]
fn state_round_trip_continues_bit_identically() {
    let h = 0.01;
    let samples = signal(60, h);
    let mut f = fixture();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    for s in &samples[..30] {
        set_inputs(&mut f, s);
        f.dvm.do_step(s.time_s, h, &f.log).unwrap();
    }
    let saved = f.dvm.state();
    let rest = |f: &mut Fixture| -> Vec<u64> {
        samples[30..]
            .iter()
            .map(|s| {
                set_inputs(f, s);
                let y = f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap();
                f.dvm.do_step(s.time_s, h, &f.log).unwrap();
                y.to_bits()
            })
            .collect()
    };
    let first = rest(&mut f);
    f.dvm.set_state(&saved).unwrap();
    assert_eq!(rest(&mut f), first);
    // into a fresh instance that has different parameters before the restore
    let mut other = fixture();
    other
        .dvm
        .set_real(v::FINAL_DRIVE_RATIO, 9.0, &other.log)
        .unwrap();
    other.dvm.set_state(&saved).unwrap();
    assert_eq!(other.dvm.get_real(v::FINAL_DRIVE_RATIO).unwrap(), 3.075);
    assert_eq!(rest(&mut other), first);
    // truncated bytes are refused
    assert!(f.dvm.set_state(&saved[..saved.len() - 3]).is_err());
}

#[test]
fn variable_table_holds_the_demo_vehicle_defaults_of_the_spec() {
    let table = Dvm::variables();
    let start = |name: &str| {
        table
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{name} missing"))
            .start
            .clone()
    };
    // Demo vehicle: final drive 3.075, 3rd gear 1.950, 8th 0.673; inertias 0.18 / 0.12 / 0.035;
    // Method defaults: filter order 2, cutoff 1 Hz, 5 iterations, 0.1 N·m; ±5 %; gate gear 3, 70 °C.
    assert_eq!(start("finalDriveRatio"), Some(Start::Real(3.075)));
    assert_eq!(start("gearRatio[3]"), Some(Start::Real(1.950)));
    assert_eq!(start("gearRatio[8]"), Some(Start::Real(0.673)));
    assert_eq!(start("inertia.engine"), Some(Start::Real(0.18)));
    assert_eq!(start("inertia.converter"), Some(Start::Real(0.12)));
    assert_eq!(start("inertia.gearbox"), Some(Start::Real(0.035)));
    assert_eq!(start("filter.order"), Some(Start::Integer(2)));
    assert_eq!(start("filter.cutoffFrequency"), Some(Start::Real(1.0)));
    assert_eq!(
        start("lossIteration.maxIterations"),
        Some(Start::Integer(5))
    );
    assert_eq!(start("lossIteration.tolerance"), Some(Start::Real(0.1)));
    assert_eq!(start("tolerance"), Some(Start::Real(0.05)));
    assert_eq!(start("toleranceAbsolute"), Some(Start::Real(5.0)));
    assert_eq!(start("gate.gear"), Some(Start::Integer(3)));
    assert_eq!(start("gate.minOilTemperature"), Some(Start::Real(343.15)));
    assert_eq!(start("wheelSign.right"), Some(Start::Real(-1.0)));
    assert_eq!(
        start("table.residualLoss"),
        Some(Start::String("residual_loss.csv".into()))
    );
    // names are unique, value references unique
    let mut names: Vec<&str> = table.iter().map(|v| v.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), table.len());
    let mut refs: Vec<u32> = table.iter().map(|v| v.value_reference).collect();
    refs.sort_unstable();
    refs.dedup();
    assert_eq!(refs.len(), table.len());
}

#[test]
fn every_spec_variable_is_in_the_table() {
    let spec = [
        "wheelTorqueLeft",
        "wheelTorqueRight",
        "engineSpeed",
        "turbineSpeed",
        "gearboxOutputSpeed",
        "gear",
        "oilTemperature",
        "lockupClosed",
        "referenceTorque",
        "crankshaftTorque",
        "torque.wheelSum",
        "torque.gearboxOutput",
        "torque.gearboxInput",
        "torque.converterEfficiency",
        "torque.oilPump",
        "torque.converter",
        "crankshaftTorqueVariant[1]",
        "crankshaftTorqueVariant[4]",
        "referenceTorqueFiltered",
        "deviation",
        "relativeDeviation",
        "withinTolerance",
        "evaluationValid",
        "tableClamped",
        "inputValid",
        "gearboxLossIterations",
        "wheelSign.left",
        "wheelSign.right",
        "wheelGain.left",
        "wheelGain.right",
        "wheelOffset.left",
        "wheelOffset.right",
        "finalDriveRatio",
        "finalDriveEfficiency",
        "gearRatio[1]",
        "gearRatio[8]",
        "inertia.output",
        "inertia.gearbox",
        "inertia.converter",
        "inertia.engine",
        "filter.order",
        "filter.cutoffFrequency",
        "lossIteration.maxIterations",
        "lossIteration.tolerance",
        "tolerance",
        "toleranceAbsolute",
        "referenceDelay",
        "gate.gear",
        "gate.minOilTemperature",
        "compensateEngineInertia",
        "compensateResidualLoss",
        "table.gearboxLoss",
        "table.oilPumpLoss",
        "table.converter",
        "table.residualLoss",
    ];
    let table = Dvm::variables();
    for name in spec {
        assert!(table.iter().any(|v| v.name == name), "{name} missing");
    }
    assert_eq!(table.len(), 9 + 7 + 4 + 3 + 4 + 1 + 8 + 8 + 4 + 8 + 3 + 4);
}

#[test]
fn after_a_step_the_outputs_stay_those_of_the_stepped_sample_until_an_input_is_set() {
    let h = 0.01;
    let samples = signal(3, h);
    let mut f = fixture();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    set_inputs(&mut f, &samples[0]);
    let y0 = f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap();
    f.dvm.do_step(0.0, h, &f.log).unwrap();
    assert_eq!(f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap(), y0);
    // no input set: the step at t1 takes the held inputs of t0
    f.dvm.do_step(h, h, &f.log).unwrap();
    let mut sequence = vec![
        samples[0],
        RawSample {
            time_s: h,
            ..samples[0]
        },
    ];
    let held = run_causal(&ChainParameters::default(), &tables(), &sequence).unwrap();
    let y1 = f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap();
    assert!(
        (y1 - held[1].stages.crankshaft_torque_nm).abs() < 1e-9,
        "{y1} vs {:?}",
        held[1]
    );
    // setting an input at t2 shows sample 2 on top of the two committed samples
    set_inputs(&mut f, &samples[2]);
    sequence.push(samples[2]);
    let all = run_causal(&ChainParameters::default(), &tables(), &sequence).unwrap();
    let y2 = f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap();
    assert!(
        (y2 - all[2].stages.crankshaft_torque_nm).abs() < 1e-9,
        "{y2} vs {:?}",
        all[2]
    );
    assert_ne!(y2, y1);
}

#[test]
fn every_chain_output_name_is_an_output_of_the_fmu() {
    // `processed.csv` and the FMU reference CSVs are written under these names; an FMU
    // importer must find each of them among the FMU's outputs.
    let table = <Dvm as Model>::variables();
    for name in crankcheck::chain::OUTPUT_NAMES {
        let variable = table.iter().find(|var| var.name == name);
        match variable {
            Some(var) => assert_eq!(
                var.causality,
                crankcheck_fmi2_export::Causality::Output,
                "{name}: expected causality output"
            ),
            None => panic!("{name}: not a variable of CrankshaftTorqueDVM"),
        }
    }
}

#[test]
fn one_get_reals_call_serves_every_real_output_as_the_chain_computes_them() {
    let h = 0.01;
    let samples = signal(120, h);
    let expected = run_causal(&ChainParameters::default(), &tables(), &samples).unwrap();
    let mut f = fixture();
    f.dvm.setup_experiment(0.0, None, None).unwrap();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    // An input and a parameter among the 14 Real outputs (value references 100–113).
    let mut vrs: Vec<u32> = (v::CRANKSHAFT_TORQUE..=v::RELATIVE_DEVIATION).collect();
    vrs.insert(3, v::ENGINE_SPEED);
    vrs.push(v::FINAL_DRIVE_RATIO);
    let inputs: Vec<u32> = (v::WHEEL_TORQUE_LEFT..=v::REFERENCE_TORQUE).collect();
    for (k, (s, e)) in samples.iter().zip(&expected).enumerate() {
        // The Real inputs in one call, as fmi2SetReal passes them.
        let reals = [
            s.wheel_torque_left_nm,
            s.wheel_torque_right_nm,
            s.engine_speed_rad_s,
            s.turbine_speed_rad_s,
            s.gearbox_output_speed_rad_s,
            s.oil_temperature_k,
            s.reference_torque_nm,
        ];
        f.dvm.set_reals(&inputs, &reals, &f.log).unwrap();
        f.dvm.set_integer(v::GEAR, s.gear, &f.log).unwrap();
        f.dvm
            .set_boolean(v::LOCKUP_CLOSED, s.lockup_closed, &f.log)
            .unwrap();
        let mut flags = [true; 4];
        let flag_vrs = [
            v::WITHIN_TOLERANCE,
            v::EVALUATION_VALID,
            v::TABLE_CLAMPED,
            v::INPUT_VALID,
        ];
        f.dvm.get_booleans(&flag_vrs, &mut flags).unwrap();
        assert_eq!(
            flags,
            [
                e.within_tolerance,
                e.evaluation_valid,
                e.stages.table_clamped,
                e.input_valid
            ],
            "sample {k}"
        );
        let mut values = vec![f64::NAN; vrs.len()];
        f.dvm.get_reals(&vrs, &mut values).unwrap();
        let st = &e.stages;
        let want = [
            st.crankshaft_torque_nm,
            st.wheel_sum_nm,
            st.gearbox_output_nm,
            s.engine_speed_rad_s,
            st.gearbox_input_nm,
            st.converter_efficiency_nm,
            st.oil_pump_nm,
            st.converter_nm,
            st.variants_nm[0],
            st.variants_nm[1],
            st.variants_nm[2],
            st.variants_nm[3],
            e.reference_filtered_nm,
            e.deviation_nm,
            e.relative_deviation,
            ChainParameters::default().final_drive_ratio,
        ];
        for (i, (a, b)) in values.iter().zip(want).enumerate() {
            let close = (a - b).abs() <= 1e-12 * b.abs().max(1.0) || (a.is_nan() && b.is_nan());
            assert!(close, "sample {k}, vr {}: {a} vs {b}", vrs[i]);
        }
        // The batch reads what one-by-one reads, bit for bit.
        for (vr, value) in vrs.iter().zip(&values) {
            assert_eq!(f.dvm.get_real(*vr).unwrap().to_bits(), value.to_bits());
        }
        assert_eq!(
            f.dvm.do_step(s.time_s, h, &f.log),
            Ok(StepOutcome::Complete)
        );
    }
    let mut one = [0.0];
    assert_eq!(
        f.dvm.get_reals(&[v::WITHIN_TOLERANCE], &mut one),
        Err(ModelError::UnknownValueReference(v::WITHIN_TOLERANCE))
    );
}

#[test]
fn runs_of_consecutive_references_read_what_single_reads_give() {
    let h = 0.01;
    let samples = signal(40, h);
    let mut f = fixture();
    f.dvm.setup_experiment(0.0, None, None).unwrap();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    let lists: [Vec<u32>; 5] = [
        (v::CRANKSHAFT_TORQUE..=v::RELATIVE_DEVIATION).collect(),
        (v::TORQUE_OIL_PUMP..=v::DEVIATION).collect(),
        vec![v::RELATIVE_DEVIATION],
        vec![v::DEVIATION, v::RELATIVE_DEVIATION],
        vec![v::DEVIATION, v::DEVIATION],
    ];
    for (k, s) in samples.iter().enumerate() {
        set_inputs(&mut f, s);
        for vrs in &lists {
            let mut values = vec![f64::NAN; vrs.len()];
            f.dvm.get_reals(vrs, &mut values).unwrap();
            for (vr, value) in vrs.iter().zip(&values) {
                let single = f.dvm.get_real(*vr).unwrap();
                assert_eq!(single.to_bits(), value.to_bits(), "sample {k}, vr {vr}");
            }
        }
        // A run past the last Real output: the flag after it is not a Real.
        let mut two = [0.0; 2];
        assert!(
            f.dvm
                .get_reals(&[v::RELATIVE_DEVIATION, v::WITHIN_TOLERANCE], &mut two)
                .is_err()
        );
        let flag_vrs: Vec<u32> = (v::WITHIN_TOLERANCE..=v::INPUT_VALID).collect();
        let mut flags = [false; 4];
        f.dvm.get_booleans(&flag_vrs[1..], &mut flags[..3]).unwrap();
        for (vr, flag) in flag_vrs[1..].iter().zip(&flags) {
            assert_eq!(
                f.dvm.get_boolean(*vr).unwrap(),
                *flag,
                "sample {k}, vr {vr}"
            );
        }
        f.dvm.do_step(s.time_s, h, &f.log).unwrap();
    }
}

#[test]
fn a_step_beyond_the_nyquist_limit_is_filtered_and_logged_once() {
    // 60 Hz at 10 ms steps: the cutoff is above the 50 Hz Nyquist frequency. The step runs
    // (the pre-warping is clamped), the outputs stay finite and bounded, and the log says so.
    let h = 0.01;
    let samples = signal(40, h);
    let mut f = fixture();
    f.dvm.set_real(v::FILTER_CUTOFF, 60.0, &f.log).unwrap();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    for s in &samples {
        set_inputs(&mut f, s);
        let y = f.dvm.get_real(v::TORQUE_WHEEL_SUM).unwrap();
        let x = s.wheel_torque_left_nm - s.wheel_torque_right_nm;
        assert!((y - x).abs() < 100.0, "{y} vs {x}");
        assert_eq!(
            f.dvm.do_step(s.time_s, h, &f.log),
            Ok(StepOutcome::Complete)
        );
    }
    let warnings: Vec<_> = f
        .log
        .messages()
        .iter()
        .filter(|(_, m)| m.contains("Nyquist"))
        .map(|(_, m)| m.clone())
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains("filter.cutoffFrequency 60 Hz"),
        "{}",
        warnings[0]
    );
}

/// Steps `h_k` from a seeded generator: mostly 10 ms, otherwise log-uniform in 1 µs … 2 s.
fn random_steps(n: usize, seed: u64) -> Vec<f64> {
    let mut state = seed;
    let mut uniform = move || {
        // xorshift64*: deterministic, no dependency.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    (0..n)
        .map(|_| {
            if uniform() < 0.6 {
                0.01
            } else {
                10f64.powf(-6.0 + uniform() * (6.0 + 2f64.log10()))
            }
        })
        .collect()
}

#[test]
fn any_step_sequence_equals_the_causal_chain_bit_for_bit() {
    // An importer that sums its steps: t_k = t_(k-1) + h_(k-1), with steps from 1 µs to 2 s.
    let steps = random_steps(300, 7);
    let mut samples = signal(300, 0.01);
    for k in 1..samples.len() {
        samples[k].time_s = samples[k - 1].time_s + steps[k - 1];
    }
    let mut f = fixture();
    f.dvm.setup_experiment(0.0, None, None).unwrap();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    let got: Vec<[f64; 3]> = samples
        .iter()
        .zip(&steps)
        .map(|(s, &h)| {
            set_inputs(&mut f, s);
            let out = [
                f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap(),
                f.dvm.get_real(v::REFERENCE_TORQUE_FILTERED).unwrap(),
                f.dvm.get_real(v::TORQUE_GEARBOX_INPUT).unwrap(),
            ];
            f.dvm.do_step(s.time_s, h, &f.log).unwrap();
            out
        })
        .collect();
    assert!(steps.iter().any(|&h| h < 1e-5) && steps.iter().any(|&h| h > 0.45));
    assert_equals_run_causal(&got, &samples);
}

#[test]
fn constant_inputs_give_constant_outputs_over_step_changes() {
    let steps: Vec<f64> = [0.01; 30]
        .into_iter()
        .chain([0.005])
        .chain([0.01; 30])
        .chain([1e-6])
        .chain([0.01; 30])
        .chain([2.0])
        .chain([0.01; 10])
        .collect();
    let s = signal(1, 0.01)[0];
    let mut f = fixture();
    f.dvm.setup_experiment(0.0, None, None).unwrap();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    set_inputs(&mut f, &s);
    let all: Vec<u32> = (v::CRANKSHAFT_TORQUE..=v::RELATIVE_DEVIATION).collect();
    let mut first = vec![0.0; all.len()];
    f.dvm.get_reals(&all, &mut first).unwrap();
    assert!(first[0] > 50.0, "{first:?}");
    let mut t = 0.0;
    for (k, h) in steps.iter().enumerate() {
        let mut now = vec![0.0; all.len()];
        f.dvm.get_reals(&all, &mut now).unwrap();
        for (i, (a, b)) in now.iter().zip(&first).enumerate() {
            assert!((a - b).abs() <= 1e-9, "step {k}, vr {}: {a} vs {b}", all[i]);
        }
        f.dvm.do_step(t, *h, &f.log).unwrap();
        t += h;
    }
}

#[test]
fn with_a_reference_delay_on_a_grid_the_outputs_agree_to_rounding_and_the_memories_exactly() {
    // The outputs read before fmi2DoStep(t_k) are evaluated at the FMU's time t_(k-1) + h;
    // on a grid t_k = k·h the delayed reference is interpolated at a time one ulp off on
    // some steps (a rounding difference), while the memories take the importer's t_k.
    let h = 0.01;
    let samples = signal(200, h);
    let mut f = fixture();
    f.dvm.set_real(v::REFERENCE_DELAY, 0.035, &f.log).unwrap();
    let got = run(&mut f, &samples, h);
    let params = ChainParameters {
        reference_delay_s: 0.035,
        ..ChainParameters::default()
    };
    let expected = run_causal(&params, &tables(), &samples).unwrap();
    for (k, (g, e)) in got.iter().zip(&expected).enumerate() {
        let want = e.reference_filtered_nm;
        assert!(
            (g[1] - want).abs() <= 1e-12 * want.abs(),
            "sample {k}: {} vs {want}",
            g[1]
        );
        assert_eq!(
            g[0].to_bits(),
            e.stages.crankshaft_torque_nm.to_bits(),
            "sample {k}"
        );
    }
    // The memories are the chain's on the importer's grid: the next sample agrees exactly.
    let mut chain = crankcheck::chain::CausalChain::new(params, tables()).unwrap();
    for s in &samples {
        chain.step(s).unwrap();
    }
    let next = RawSample {
        time_s: 200.0 * h,
        ..samples[199]
    };
    set_inputs(&mut f, &next);
    let y = f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap();
    assert_eq!(
        y.to_bits(),
        chain
            .evaluate(&next)
            .unwrap()
            .stages
            .crankshaft_torque_nm
            .to_bits()
    );
}

#[test]
fn table_files_must_be_regular_and_not_too_large() {
    let big = {
        let f = fixture();
        let path = f._dir.path().join("huge.csv");
        let file = std::fs::File::create(&path).unwrap();
        // Sparse: no disk is used.
        file.set_len(crankshaft_torque_dvm::MAX_TABLE_FILE_BYTES + 1)
            .unwrap();
        (f, "huge.csv")
    };
    let mut cases = vec![
        (fixture(), "/dev/zero", "not a regular file"),
        (fixture(), ".", "not a regular file"),
    ];
    cases.push((big.0, big.1, "more than the 67108864 bytes"));
    for (mut f, file, why) in cases {
        f.dvm
            .set_string(v::TABLE_GEARBOX_LOSS, file, &f.log)
            .unwrap();
        let error = f.dvm.exit_initialization_mode(&f.log).unwrap_err();
        let text = error.to_string();
        assert!(
            matches!(&error, ModelError::Parameter { name, .. } if name == "table.gearboxLoss"),
            "{text}"
        );
        assert!(
            text.contains(why) && text.contains(file.trim_start_matches('.')),
            "{text}"
        );
    }
}

#[test]
fn the_outputs_shown_after_a_step_survive_a_state_round_trip() {
    let h = 0.01;
    let samples = signal(20, h);
    let mut f = fixture();
    f.dvm.exit_initialization_mode(&f.log).unwrap();
    for s in &samples {
        set_inputs(&mut f, s);
        f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap();
        f.dvm.do_step(s.time_s, h, &f.log).unwrap();
    }
    let shown = f.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap();
    let saved = f.dvm.state();
    let mut other = fixture();
    other.dvm.set_state(&saved).unwrap();
    assert_eq!(other.dvm.get_real(v::CRANKSHAFT_TORQUE).unwrap(), shown);
}
