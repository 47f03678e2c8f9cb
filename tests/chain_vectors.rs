//! The whole chain against an independent numpy/scipy implementation
//! (`tests/vectors/chain/generate_chain_vectors.py` writes the vectors and says how they are
//! computed): the offline chain (zero-phase) and the online chain (causal), every output of
//! the FMU interface on a 10 s log with plateaus, coasting, an open lock-up phase and a shift.
//!
//! Criterion: `|rust − python| ≤ 1e-8·max(1, |python|)` per sample and output (the filters
//! agree to ~1e-12, the Python loss inversion is exact and the Rust one iterates to 1e-11 N·m);
//! the online form outputs sample 0 unfiltered, where `sosfilt` returns it to rounding, so its
//! accelerations differ by ~1e-10 relative at sample 1. The booleans must agree exactly, except
//! where the relative deviation lies within 1e-9 of the band edge.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crankcheck::chain::{ChainOutputs, FilterMode, RawSample, Tables, run_causal, run_offline};
use crankcheck::params::{ChainParameters, LossIteration, WheelSensors};

fn path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/vectors/chain")
        .join(file)
}

fn text(file: &str) -> String {
    std::fs::read_to_string(path(file)).unwrap()
}

fn columns(file: &str) -> BTreeMap<String, Vec<f64>> {
    let mut reader = csv::Reader::from_path(path(file)).unwrap();
    let headers: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    let mut out: BTreeMap<String, Vec<f64>> =
        headers.iter().map(|h| (h.clone(), Vec::new())).collect();
    for record in reader.records() {
        let record = record.unwrap();
        for (h, v) in headers.iter().zip(record.iter()) {
            out.get_mut(h).unwrap().push(v.parse().unwrap());
        }
    }
    out
}

fn setup() -> (ChainParameters, Tables, Vec<RawSample>) {
    let p = ChainParameters {
        wheel: WheelSensors {
            gain_left: 1.01,
            gain_right: 0.99,
            offset_left_nm: 4.0,
            offset_right_nm: -2.0,
            ..WheelSensors::default()
        },
        loss_iteration: LossIteration {
            max_iterations: 100,
            tolerance_nm: 1e-11,
        },
        ..ChainParameters::default()
    };
    let (g, o, c, r) = (
        text("gearbox_loss.csv"),
        text("oil_pump_loss.csv"),
        text("converter.csv"),
        text("residual.csv"),
    );
    let tables = Tables::from_csv(
        ("gearbox_loss.csv", &g),
        ("oil_pump_loss.csv", &o),
        ("converter.csv", &c),
        ("residual.csv", &r),
    )
    .unwrap();
    let x = columns("inputs.csv");
    let samples = (0..x["time"].len())
        .map(|k| RawSample {
            time_s: x["time"][k],
            wheel_torque_left_nm: x["wheelTorqueLeft"][k],
            wheel_torque_right_nm: x["wheelTorqueRight"][k],
            engine_speed_rad_s: x["engineSpeed"][k],
            turbine_speed_rad_s: x["turbineSpeed"][k],
            gearbox_output_speed_rad_s: x["gearboxOutputSpeed"][k],
            gear: x["gear"][k] as i32,
            oil_temperature_k: x["oilTemperature"][k],
            lockup_closed: x["lockupClosed"][k] != 0.0,
            reference_torque_nm: x["referenceTorque"][k],
        })
        .collect();
    (p, tables, samples)
}

/// Reads one output of a sample.
type Getter = fn(&ChainOutputs) -> f64;

fn compare(rust: &[ChainOutputs], file: &str) {
    let py = columns(file);
    assert_eq!(rust.len(), py["time"].len());
    let fields: [(&str, Getter); 16] = [
        ("torque.wheelSum", |o| o.stages.wheel_sum_nm),
        ("torque.gearboxOutput", |o| o.stages.gearbox_output_nm),
        ("torque.gearboxInput", |o| o.stages.gearbox_input_nm),
        ("torque.converterEfficiency", |o| {
            o.stages.converter_efficiency_nm
        }),
        ("torque.oilPump", |o| o.stages.oil_pump_nm),
        ("torque.converter", |o| o.stages.converter_nm),
        ("crankshaftTorqueVariant[1]", |o| o.stages.variants_nm[0]),
        ("crankshaftTorqueVariant[2]", |o| o.stages.variants_nm[1]),
        ("crankshaftTorqueVariant[3]", |o| o.stages.variants_nm[2]),
        ("crankshaftTorqueVariant[4]", |o| o.stages.variants_nm[3]),
        ("crankshaftTorque", |o| o.stages.crankshaft_torque_nm),
        ("referenceTorqueFiltered", |o| o.reference_filtered_nm),
        ("deviation", |o| o.deviation_nm),
        ("relativeDeviation", |o| o.relative_deviation),
        ("engineAcceleration", |o| {
            o.inputs.engine_acceleration_rad_s2
        }),
        ("evaluationValid", |o| {
            f64::from(u8::from(o.evaluation_valid))
        }),
    ];
    let mut worst = 0.0f64;
    for (name, get) in fields {
        for (k, o) in rust.iter().enumerate() {
            let (r, s) = (get(o), py[name][k]);
            let err = (r - s).abs() / s.abs().max(1.0);
            worst = worst.max(err);
            assert!(
                err <= 1e-8,
                "{file}: {name} at sample {k}: rust {r}, python {s}"
            );
        }
    }
    let mut evaluated = 0;
    for (k, o) in rust.iter().enumerate() {
        let edge = (o.relative_deviation.abs() - 0.05).abs() < 1e-9;
        if !edge {
            assert_eq!(
                o.within_tolerance,
                py["withinTolerance"][k] != 0.0,
                "{file}: withinTolerance at {k}"
            );
        }
        evaluated += usize::from(o.evaluation_valid);
        assert!(!o.stages.table_clamped, "{file}: sample {k} clamped");
    }
    // The log is built so that part of it passes the gate and part does not.
    assert!(
        evaluated > 100 && evaluated < rust.len() - 100,
        "{evaluated} evaluated"
    );
    eprintln!("{file}: worst relative difference {worst:e}");
}

#[test]
fn offline_zero_phase_matches_scipy_reference() {
    let (p, t, s) = setup();
    compare(
        &run_offline(&p, &t, &s, FilterMode::ZeroPhase).unwrap(),
        "zero_phase.csv",
    );
}

#[test]
fn online_causal_matches_scipy_reference() {
    let (p, t, s) = setup();
    compare(&run_causal(&p, &t, &s).unwrap(), "causal.csv");
    compare(
        &run_offline(&p, &t, &s, FilterMode::Causal).unwrap(),
        "causal.csv",
    );
}
