//! The DriverScenario adapter through the layer's safe trait.

use crankcheck_fmi2_export::{InstantiateContext, Logger, Model, ModelError};
use driver_scenario::*;

fn instance() -> DriverScenarioFmu {
    let context = InstantiateContext {
        instance_name: "test",
        resources: None,
        visible: false,
    };
    DriverScenarioFmu::instantiate(&context, &Logger::memory("test")).unwrap()
}

#[test]
fn scenario_1_schedule_through_the_fmu() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    fmu.setup_experiment(10.0, None, None).unwrap();
    fmu.exit_initialization_mode(&log).unwrap();
    assert_eq!(fmu.get_real(TORQUE_REQUEST).unwrap(), 20.0);
    // Scenario time counts from the start time: 10 s + 5 s is inside the 250 N·m plateau.
    fmu.do_step(10.0, 5.0, &log).unwrap();
    assert_eq!(fmu.get_real(TORQUE_REQUEST).unwrap(), 250.0);
    assert_eq!(fmu.get_integer(GEAR_REQUEST).unwrap(), 3);
    assert!(fmu.get_boolean(LOCKUP_COMMAND).unwrap());
    let mut restored = instance();
    restored.set_state(&fmu.state()).unwrap();
    assert_eq!(restored.get_real(TORQUE_REQUEST).unwrap(), 250.0);
}

#[test]
fn unknown_scenario_is_named() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    fmu.set_integer(SCENARIO, 9, &log).unwrap();
    match fmu.exit_initialization_mode(&log) {
        Err(ModelError::Parameter { name, message }) => {
            assert_eq!(name, "scenario");
            // The valid numbers are listed, the wrong one named.
            assert!(
                message.contains("7 (") && message.contains("got 9"),
                "{message}"
            );
        }
        other => panic!("{other:?}"),
    }
}

/// Inputs that move: a car speeding up at 1 m/s² in 3rd, engine speed through the gear.
fn inputs_at(t: f64) -> (f64, f64, i32) {
    let v = (t * 1.0).min(25.0);
    (v, (v / 0.32 * 1.95 * 3.075).max(78.54), 3)
}

fn set_inputs(fmu: &mut DriverScenarioFmu, t: f64, log: &Logger) {
    let (v, w, g) = inputs_at(t);
    fmu.set_real(VEHICLE_SPEED, v, log).unwrap();
    fmu.set_real(ENGINE_SPEED, w, log).unwrap();
    fmu.set_integer(GEAR, g, log).unwrap();
}

fn outputs(fmu: &mut DriverScenarioFmu) -> (f64, i32, bool, f64, f64) {
    (
        fmu.get_real(TORQUE_REQUEST).unwrap(),
        fmu.get_integer(GEAR_REQUEST).unwrap(),
        fmu.get_boolean(LOCKUP_COMMAND).unwrap(),
        fmu.get_real(PEDAL).unwrap(),
        fmu.get_real(BRAKE_TORQUE).unwrap(),
    )
}

#[test]
fn the_fmu_steps_the_plant_driver_with_the_inputs_of_the_step_start() {
    use crankcheck_plant::driver::{Driver, DriverInputs};
    let log = Logger::memory("test");
    for scenario in 1..=7 {
        let mut fmu = instance();
        fmu.set_integer(SCENARIO, scenario, &log).unwrap();
        fmu.setup_experiment(5.0, None, None).unwrap();
        set_inputs(&mut fmu, 0.0, &log);
        fmu.exit_initialization_mode(&log).unwrap();
        let (v, w, g) = inputs_at(0.0);
        let start = DriverInputs {
            vehicle_speed_m_s: v,
            engine_speed_rad_s: w,
            gear: g,
        };
        let mut driver = Driver::new(scenario, start).unwrap();
        let mut saved = None;
        for k in 0..400 {
            let t = k as f64 * 0.05;
            set_inputs(&mut fmu, t, &log);
            fmu.do_step(5.0 + t, 0.05, &log).unwrap();
            let (v, w, g) = inputs_at(t);
            let inputs = DriverInputs {
                vehicle_speed_m_s: v,
                engine_speed_rad_s: w,
                gear: g,
            };
            driver.advance_to(5.0 + t + 0.05 - 5.0, inputs).unwrap();
            let d = driver.outputs();
            let expected = (
                d.torque_request_nm,
                d.gear_request,
                d.lockup_command,
                d.pedal,
                d.brake_torque_nm,
            );
            assert_eq!(outputs(&mut fmu), expected, "scenario {scenario}, t {t}");
            // Setting an input changes no output before the next step.
            fmu.set_real(VEHICLE_SPEED, 99.0, &log).unwrap();
            assert_eq!(outputs(&mut fmu), expected);
            if k == 200 {
                saved = Some((fmu.state(), expected));
            }
        }
        // A state saved mid-run continues as the original did.
        let (bytes, at_save) = saved.unwrap();
        let mut restored = instance();
        restored.set_state(&bytes).unwrap();
        assert_eq!(outputs(&mut restored), at_save);
        let mut again = instance();
        again.set_state(&bytes).unwrap();
        for k in 201..260 {
            let t = k as f64 * 0.05;
            set_inputs(&mut restored, t, &log);
            set_inputs(&mut again, t, &log);
            restored.do_step(5.0 + t, 0.05, &log).unwrap();
            again.do_step(5.0 + t, 0.05, &log).unwrap();
            assert_eq!(outputs(&mut restored), outputs(&mut again));
        }
        assert_eq!(restored.state(), again.state());
    }
}

#[test]
fn a_corrupt_state_is_refused() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    fmu.set_integer(SCENARIO, 4, &log).unwrap();
    fmu.exit_initialization_mode(&log).unwrap();
    let good = fmu.state();
    let mut other = instance();
    assert!(other.set_state(&good[..good.len() - 1]).is_err());
    // The scenario number (first four bytes) 9 does not exist.
    let mut bad = good.clone();
    bad[..4].copy_from_slice(&9u32.to_le_bytes());
    assert!(other.set_state(&bad).is_err());
    assert!(other.set_state(&good).is_ok());
}

#[test]
fn non_finite_inputs_are_refused_by_name() {
    let log = Logger::memory("test");
    let mut fmu = instance();
    let err = fmu.set_real(ENGINE_SPEED, f64::NAN, &log).unwrap_err();
    assert!(format!("{err:?}").contains("engineSpeed"), "{err:?}");
}
