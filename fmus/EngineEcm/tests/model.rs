//! The EngineEcm adapter through the layer's safe trait (modelDescription.xml is written from
//! the variable table and compared in `src/variables.rs`): outputs against the plant model, no direct feedthrough, FMU states.

use crankcheck_fmi2_export::{InstantiateContext, Logger, Model, ModelError};
use crankcheck_plant::engine_ecm::{EngineEcm, EngineEcmInputs, EngineEcmParams};
use engine_ecm::*;

const XML: &str = include_str!("../../../modelDescription/EngineEcm.xml");

fn instance() -> EngineEcmFmu {
    let context = InstantiateContext {
        instance_name: "test",
        resources: None,
        visible: false,
    };
    EngineEcmFmu::instantiate(&context, &Logger::memory("test")).unwrap()
}

#[test]
fn model_description_declares_no_direct_feedthrough() {
    // Honest ModelStructure: no output depends directly on an input.
    assert_eq!(XML.matches("dependencies=\"\"").count(), 2);
}

#[test]
fn outputs_equal_the_plant_model_and_ignore_same_instant_inputs() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    fmu.exit_initialization_mode(&log).unwrap();
    let mut model = EngineEcm::new(
        EngineEcmParams::default(),
        0.0,
        EngineEcmInputs {
            torque_request_nm: START_TORQUE_REQUEST_NM,
            engine_speed_rad_s: START_ENGINE_SPEED_RAD_S,
            torque_intervention_nm: START_TORQUE_INTERVENTION_NM,
        },
    )
    .unwrap();
    for k in 0..60 {
        let inputs = EngineEcmInputs {
            torque_request_nm: if k < 30 { 300.0 } else { 0.0 },
            engine_speed_rad_s: 200.0 + k as f64,
            torque_intervention_nm: if (10..20).contains(&k) { 60.0 } else { 0.0 },
        };
        fmu.set_real(TORQUE_REQUEST, inputs.torque_request_nm, &log)
            .unwrap();
        fmu.set_real(TORQUE_INTERVENTION, inputs.torque_intervention_nm, &log)
            .unwrap();
        fmu.set_real(ENGINE_SPEED, inputs.engine_speed_rad_s, &log)
            .unwrap();
        fmu.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
        model.do_step(inputs, 0.01).unwrap();
        let before = fmu.get_real(REFERENCE_TORQUE).unwrap();
        assert_eq!(before, model.reference_torque_nm());
        assert_eq!(
            fmu.get_real(TRUE_CRANKSHAFT_TORQUE).unwrap(),
            model.true_crankshaft_torque_nm()
        );
        // Setting the next inputs does not change the outputs at this instant.
        fmu.set_real(ENGINE_SPEED, 600.0, &log).unwrap();
        fmu.set_real(TORQUE_REQUEST, 50.0, &log).unwrap();
        fmu.set_real(TORQUE_INTERVENTION, 100.0, &log).unwrap();
        assert_eq!(fmu.get_real(REFERENCE_TORQUE).unwrap(), before);
    }
}

#[test]
fn fmu_state_round_trip_and_bad_parameter() {
    let log = Logger::memory("test");
    let mut a = instance();
    // Every new state in use: jitter (its stream and frames in flight), intervention, model lag.
    a.set_real(18, 0.002, &log).unwrap(); // ecm.canJitter
    a.set_real(13, 0.06, &log).unwrap(); // ecm.modelTimeConstant
    a.set_integer(SEED, 77, &log).unwrap();
    a.exit_initialization_mode(&log).unwrap();
    for k in 0..10 {
        a.set_real(TORQUE_REQUEST, 350.0, &log).unwrap();
        a.set_real(TORQUE_INTERVENTION, 40.0, &log).unwrap();
        a.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
    }
    let mut b = instance();
    b.set_state(&a.state()).unwrap();
    assert_eq!(b.get_integer(SEED).unwrap(), 77);
    assert_eq!(b.get_real(TORQUE_INTERVENTION).unwrap(), 40.0);
    let mut distinct = Vec::new();
    for k in 10..60 {
        for fmu in [&mut a, &mut b] {
            fmu.set_real(TORQUE_REQUEST, if k < 30 { 100.0 } else { 0.0 }, &log)
                .unwrap();
            fmu.set_real(TORQUE_INTERVENTION, if k < 15 { 40.0 } else { 0.0 }, &log)
                .unwrap();
            fmu.do_step(k as f64 * 0.004, 0.004, &log).unwrap();
        }
        let reference = a.get_real(REFERENCE_TORQUE).unwrap();
        assert_eq!(
            reference.to_bits(),
            b.get_real(REFERENCE_TORQUE).unwrap().to_bits()
        );
        assert_eq!(
            a.get_real(TRUE_CRANKSHAFT_TORQUE).unwrap().to_bits(),
            b.get_real(TRUE_CRANKSHAFT_TORQUE).unwrap().to_bits()
        );
        if !distinct.contains(&reference) {
            distinct.push(reference);
        }
    }
    assert!(distinct.len() > 5, "{distinct:?}");
    assert_eq!(a.state(), b.state());
    // A truncated state is refused and changes nothing.
    let state = a.state();
    let before = b.state();
    assert!(b.set_state(&state[..state.len() - 3]).is_err());
    assert_eq!(b.state(), before);
    let mut c = instance();
    c.set_real(8, -1.0, &log).unwrap(); // ecm.canDelay
    match c.exit_initialization_mode(&log) {
        Err(ModelError::Parameter { name, .. }) => assert_eq!(name, "ecm.canDelay"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn intervention_reduces_both_outputs_and_a_negative_one_is_refused() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    fmu.set_real(TORQUE_REQUEST, 200.0, &log).unwrap();
    fmu.set_real(ENGINE_SPEED, 209.43951023931953, &log)
        .unwrap(); // 2000 rpm
    fmu.set_real(8, 0.0, &log).unwrap(); // ecm.canDelay
    fmu.set_real(17, 0.0, &log).unwrap(); // ecm.canResolution
    fmu.set_real(4, 0.0, &log).unwrap(); // ecm.gainError
    fmu.set_real(6, 0.0, &log).unwrap(); // ecm.vvtStep
    fmu.exit_initialization_mode(&log).unwrap();
    fmu.set_real(TORQUE_INTERVENTION, 80.0, &log).unwrap();
    fmu.do_step(0.0, 0.02, &log).unwrap();
    // One spark time constant (20 ms): Δ = 80·(1 − e^(−1)) = 50.570 N.m; the ECM models
    // 1.15·Δ (ecm.interventionError = 0.15).
    let delta = 80.0 * (1.0 - (-1.0f64).exp());
    let truth = fmu.get_real(TRUE_CRANKSHAFT_TORQUE).unwrap();
    let reference = fmu.get_real(REFERENCE_TORQUE).unwrap();
    assert!((truth - (200.0 - delta)).abs() < 1e-9, "{truth}");
    assert!(
        (reference - (200.0 - 1.15 * delta)).abs() < 1e-9,
        "{reference}"
    );
    assert!(fmu.set_real(TORQUE_INTERVENTION, -1.0, &log).is_err());
    assert_eq!(fmu.get_real(TORQUE_INTERVENTION).unwrap(), 80.0);
}
