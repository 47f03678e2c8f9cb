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
        Err(ModelError::Parameter { name, .. }) => assert_eq!(name, "scenario"),
        other => panic!("{other:?}"),
    }
}
