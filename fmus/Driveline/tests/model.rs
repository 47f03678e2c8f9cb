//! The Driveline adapter through the layer's safe trait (the C ABI is exercised from Python
//! through fmpy): XML against the variable table, outputs against the plant model, parameters,
//! FMU states.

use crankcheck_fmi2_export::xml_check::check_model_description;
use crankcheck_fmi2_export::{InstantiateContext, Logger, Model, ModelError};
use crankcheck_plant::driveline::{Driveline, DrivelineInputs, DrivelineParams, DrivelineTables};
use driveline::DrivelineFmu;
use driveline::variables as v;
use std::path::Path;

const XML: &str = include_str!("../../../modelDescription/Driveline.xml");

fn instance() -> DrivelineFmu {
    let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let context = InstantiateContext {
        instance_name: "test",
        resources: Some(&resources),
        visible: false,
    };
    DrivelineFmu::instantiate(&context, &Logger::memory("test")).unwrap()
}

#[test]
fn model_description_matches_the_variable_table() {
    let problems = check_model_description::<DrivelineFmu>(XML);
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn outputs_equal_the_plant_model() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    fmu.set_real(v::TRUE_CRANKSHAFT_TORQUE, 250.0, &log)
        .unwrap();
    fmu.set_real(24, 0.0, &log).unwrap(); // sensor.noiseStdDev
    fmu.exit_initialization_mode(&log).unwrap();
    let params = DrivelineParams {
        sensor: crankcheck_plant::driveline::SensorParams {
            noise_std_dev_nm: 0.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let inputs = |tau: f64| DrivelineInputs {
        true_crankshaft_torque_nm: tau,
        gear_request: 3,
        lockup_command: true,
    };
    let mut plant = Driveline::new(
        params,
        DrivelineTables::nominal().unwrap(),
        0.0,
        inputs(250.0),
    )
    .unwrap();
    for k in 0..50 {
        let tau = 250.0 + k as f64;
        fmu.set_real(v::TRUE_CRANKSHAFT_TORQUE, tau, &log).unwrap();
        fmu.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
        plant.do_step(inputs(tau), 0.01).unwrap();
        let o = plant.outputs(tau);
        assert_eq!(fmu.get_real(v::ENGINE_SPEED).unwrap(), o.engine_speed_rad_s);
        assert_eq!(
            fmu.get_real(v::WHEEL_TORQUE_LEFT).unwrap(),
            o.wheel_torque_left_nm
        );
        assert_eq!(
            fmu.get_real(v::WHEEL_TORQUE_RIGHT).unwrap(),
            o.wheel_torque_right_nm
        );
        assert_eq!(
            fmu.get_real(v::TRUE_GEARBOX_INPUT_TORQUE).unwrap(),
            o.internals.gearbox_input_torque_nm
        );
        assert_eq!(fmu.get_integer(v::GEAR).unwrap(), 3);
        assert!(fmu.get_boolean(v::LOCKUP_CLOSED).unwrap());
    }
}

#[test]
fn fmu_state_round_trip_continues_identically() {
    let log = Logger::memory("test");
    let mut a = instance();
    a.set_integer(v::SEED, 42, &log).unwrap();
    a.exit_initialization_mode(&log).unwrap();
    for k in 0..20 {
        a.set_real(v::TRUE_CRANKSHAFT_TORQUE, 100.0 + 10.0 * k as f64, &log)
            .unwrap();
        a.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
    }
    let saved = a.state();
    let mut b = instance();
    b.set_state(&saved).unwrap();
    for k in 20..40 {
        for fmu in [&mut a, &mut b] {
            fmu.set_real(v::TRUE_CRANKSHAFT_TORQUE, 300.0, &log)
                .unwrap();
            fmu.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
        }
        for vr in [
            v::WHEEL_TORQUE_LEFT,
            v::ENGINE_SPEED,
            v::OIL_TEMPERATURE,
            v::TRUE_GEARBOX_LOSS,
        ] {
            assert_eq!(
                a.get_real(vr).unwrap().to_bits(),
                b.get_real(vr).unwrap().to_bits()
            );
        }
    }
    assert!(b.set_state(&saved[..saved.len() - 3]).is_err());
}

#[test]
fn bad_parameters_and_tables_are_named() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    fmu.set_real(40, 1.5, &log).unwrap(); // finalDriveEfficiency
    match fmu.exit_initialization_mode(&log) {
        Err(ModelError::Parameter { name, .. }) => assert_eq!(name, "finalDriveEfficiency"),
        other => panic!("{other:?}"),
    }
    let mut fmu = instance();
    fmu.set_string(v::TABLE_GEARBOX_LOSS, "missing.csv", &log)
        .unwrap();
    let error = fmu.exit_initialization_mode(&log).unwrap_err().to_string();
    assert!(error.contains("missing.csv"), "{error}");
    let mut fmu = instance();
    fmu.set_integer(v::GEAR_REQUEST, 0, &log).unwrap();
    match fmu.exit_initialization_mode(&log) {
        Err(ModelError::Parameter { name, .. }) => assert_eq!(name, "gearRequest"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn parameter_starts_are_the_plant_defaults() {
    let mut fmu = instance();
    let mut defaults = DrivelineParams::default();
    for (vr, name, ..) in v::real_parameters() {
        let expected = *v::real_parameter(&mut defaults, vr).unwrap();
        assert_eq!(fmu.get_real(vr).unwrap(), expected, "{name}");
    }
    // Spot checks against the spec's demo vehicle.
    assert_eq!(fmu.get_real(39).unwrap(), 3.075);
    assert_eq!(fmu.get_real(43).unwrap(), 1.95);
    assert_eq!(fmu.get_real(32).unwrap(), 1700.0);
}
