//! The Driveline adapter through the layer's safe trait (the C ABI is exercised from Python
//! through fmpy; modelDescription.xml is written from the variable table and compared in
//! `src/variables.rs`): outputs against the plant model, parameters, FMU states.

use crankcheck_fmi2_export::{InstantiateContext, Logger, Model, ModelError};
use crankcheck_plant::driveline::{Driveline, DrivelineInputs, DrivelineParams};
use driveline::DrivelineFmu;
use driveline::variables as v;
use std::path::Path;

fn instance() -> DrivelineFmu {
    // What `cargo xtask fmus` packs under `resources/` (the plant reads none of it).
    let resources = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/vehicle");
    let context = InstantiateContext {
        instance_name: "test",
        resources: Some(&resources),
        visible: false,
    };
    DrivelineFmu::instantiate(&context, &Logger::memory("test")).unwrap()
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
        brake_torque_nm: 0.0,
    };
    let mut plant = Driveline::new(params, 0.0, inputs(250.0)).unwrap();
    for k in 0..50 {
        let tau = 250.0 + k as f64;
        fmu.set_real(v::TRUE_CRANKSHAFT_TORQUE, tau, &log).unwrap();
        fmu.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
        plant.do_step(inputs(tau), 0.01).unwrap();
        let o = plant.outputs_with(tau);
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
            v::CAN_ENGINE_SPEED,
            v::CAN_GEARBOX_OUTPUT_SPEED,
            v::CAN_OIL_TEMPERATURE,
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
fn bad_parameters_are_named() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    fmu.set_real(40, 1.5, &log).unwrap(); // finalDriveEfficiency
    match fmu.exit_initialization_mode(&log) {
        Err(ModelError::Parameter { name, .. }) => assert_eq!(name, "finalDriveEfficiency"),
        other => panic!("{other:?}"),
    }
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

/// Every Real output in one `get_reals` call, with an input and a parameter between them.
const READ: [u32; 17] = [
    v::WHEEL_TORQUE_LEFT,
    v::WHEEL_TORQUE_RIGHT,
    v::TRUE_CRANKSHAFT_TORQUE,
    v::ENGINE_SPEED,
    v::TURBINE_SPEED,
    v::GEARBOX_OUTPUT_SPEED,
    v::OIL_TEMPERATURE,
    v::VEHICLE_SPEED,
    27, // sensor.offsetLeft
    v::TRUE_ENGINE_ACCELERATION,
    v::TRUE_OIL_PUMP_INPUT_TORQUE,
    v::TRUE_OIL_PUMP_LOSS,
    v::TRUE_GEARBOX_INPUT_TORQUE,
    v::TRUE_GEARBOX_LOSS,
    v::TRUE_GEARBOX_OUTPUT_TORQUE,
    v::TRUE_WHEEL_TORQUE,
    v::TRUE_WHEEL_TORQUE,
];

/// What [`READ`] must return: the plant's outputs under `tau`, the input, the parameter.
fn expected(plant: &Driveline, tau: f64, offset_left: f64) -> [f64; 17] {
    let o = plant.outputs_with(tau);
    let i = o.internals;
    [
        o.wheel_torque_left_nm,
        o.wheel_torque_right_nm,
        tau,
        o.engine_speed_rad_s,
        o.turbine_speed_rad_s,
        o.gearbox_output_speed_rad_s,
        o.oil_temperature_k,
        o.vehicle_speed_m_s,
        offset_left,
        i.engine_acceleration_rad_s2,
        o.oil_pump_input_torque_nm,
        i.pump_drive_torque_nm,
        i.gearbox_input_torque_nm,
        o.gearbox_loss_nm,
        i.gearbox_output_torque_nm,
        i.wheel_torque_nm,
        i.wheel_torque_nm,
    ]
}

fn bits(values: &[f64]) -> Vec<u64> {
    values.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn batched_reads_equal_the_plant_and_follow_every_change() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    let inputs = |tau: f64, gear: i32| DrivelineInputs {
        true_crankshaft_torque_nm: tau,
        gear_request: gear,
        lockup_command: true,
        brake_torque_nm: 0.0,
    };
    let plant_with = |offset_left: f64, tau: f64, gear: i32| {
        let params = DrivelineParams {
            sensor: crankcheck_plant::driveline::SensorParams {
                offset_left_nm: offset_left,
                ..Default::default()
            },
            ..Default::default()
        };
        Driveline::new(params, 0.0, inputs(tau, gear)).unwrap()
    };
    let mut values = [0.0; 17];
    // Initialization mode: each read reflects the values set so far.
    fmu.set_real(v::TRUE_CRANKSHAFT_TORQUE, 120.0, &log)
        .unwrap();
    fmu.get_reals(&READ, &mut values).unwrap();
    assert_eq!(
        bits(&values),
        bits(&expected(&plant_with(0.0, 120.0, 3), 120.0, 0.0))
    );
    fmu.set_real(27, 5.0, &log).unwrap();
    fmu.get_reals(&READ, &mut values).unwrap();
    let offset = plant_with(5.0, 120.0, 3);
    assert_eq!(bits(&values), bits(&expected(&offset, 120.0, 5.0)));
    fmu.set_real(v::TRUE_CRANKSHAFT_TORQUE, 180.0, &log)
        .unwrap();
    fmu.get_reals(&READ, &mut values).unwrap();
    assert_eq!(
        bits(&values),
        bits(&expected(&plant_with(5.0, 180.0, 3), 180.0, 5.0))
    );
    assert_eq!(fmu.get_integer(v::GEAR).unwrap(), 3);
    fmu.set_integer(v::GEAR_REQUEST, 4, &log).unwrap();
    assert_eq!(fmu.get_integer(v::GEAR).unwrap(), 4);
    fmu.get_reals(&READ, &mut values).unwrap();
    assert_eq!(
        bits(&values),
        bits(&expected(&plant_with(5.0, 180.0, 4), 180.0, 5.0))
    );
    fmu.set_integer(v::GEAR_REQUEST, 3, &log).unwrap();
    fmu.exit_initialization_mode(&log).unwrap();
    // Stepping: after each step and after a new torque without a step.
    let mut plant = plant_with(5.0, 180.0, 3);
    for k in 0..40 {
        let tau = 180.0 + 3.0 * k as f64;
        fmu.set_real(v::TRUE_CRANKSHAFT_TORQUE, tau, &log).unwrap();
        fmu.do_step(k as f64 * 0.01, 0.01, &log).unwrap();
        plant.do_step(inputs(tau, 3), 0.01).unwrap();
        fmu.get_reals(&READ, &mut values).unwrap();
        assert_eq!(bits(&values), bits(&expected(&plant, tau, 5.0)), "step {k}");
        let single = fmu.get_real(v::TRUE_GEARBOX_LOSS).unwrap();
        assert_eq!(single.to_bits(), values[13].to_bits());
        let later = tau - 50.0;
        fmu.set_real(v::TRUE_CRANKSHAFT_TORQUE, later, &log)
            .unwrap();
        fmu.get_reals(&READ, &mut values).unwrap();
        assert_eq!(
            bits(&values),
            bits(&expected(&plant, later, 5.0)),
            "step {k}"
        );
        assert!(!fmu.get_boolean(v::TRUE_TABLE_CLAMPED).unwrap());
    }
}
