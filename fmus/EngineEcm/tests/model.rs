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
        },
    )
    .unwrap();
    for k in 0..60 {
        let inputs = EngineEcmInputs {
            torque_request_nm: if k < 30 { 300.0 } else { 0.0 },
            engine_speed_rad_s: 200.0 + k as f64,
        };
        fmu.set_real(TORQUE_REQUEST, inputs.torque_request_nm, &log)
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
        assert_eq!(fmu.get_real(REFERENCE_TORQUE).unwrap(), before);
    }
}

#[test]
fn fmu_state_round_trip_and_bad_parameter() {
    let log = Logger::memory("test");
    let mut a = instance();
    a.exit_initialization_mode(&log).unwrap();
    for k in 0..10 {
        a.set_real(TORQUE_REQUEST, 350.0, &log).unwrap();
        a.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
    }
    let mut b = instance();
    b.set_state(&a.state()).unwrap();
    for k in 10..30 {
        for fmu in [&mut a, &mut b] {
            fmu.set_real(TORQUE_REQUEST, 0.0, &log).unwrap();
            fmu.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
        }
        assert_eq!(
            a.get_real(REFERENCE_TORQUE).unwrap(),
            b.get_real(REFERENCE_TORQUE).unwrap()
        );
    }
    let mut c = instance();
    c.set_real(8, -1.0, &log).unwrap(); // ecm.canDelay
    match c.exit_initialization_mode(&log) {
        Err(ModelError::Parameter { name, .. }) => assert_eq!(name, "ecm.canDelay"),
        other => panic!("{other:?}"),
    }
}
