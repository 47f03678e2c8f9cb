//! The DriverScenario FMU's interface: the variable table (value references, names, units,
//! start values, output dependencies) and the model's metadata ([`INFO`]).
//! `modelDescription/DriverScenario.xml` is written from them by `cargo xtask gen
//! model-descriptions`; a test fails while the committed file differs.

use crankcheck_fmi2_export::{
    Causality, DefaultExperiment, ModelInfo, Start, VarType, Variability, Variable,
};
use crankcheck_plant::driver::START_INPUTS;

/// The model's metadata in modelDescription.xml.
pub const INFO: ModelInfo = ModelInfo {
    description: "The demo car's driver and TCU strategy. Scenario 1, the thesis test (3rd gear, lock-up closed): 0 s cruise 20 N.m; 2.0 s 250 N.m plateau (1200-4000 rpm); 9.5 s full load to 5500 rpm; 12.5 s fuel cut, coast-down to 800 rpm; 63.9 s 60 N.m back to 1200 rpm; 69.9 s 300 N.m plateau; 76.1 s full load; 79.0 s fuel cut; 130.5 s 60 N.m; 136.4 s 350 N.m plateau; 141.8 s full load; 144.6 s fuel cut; end 190.3 s. Scenario 2: fuel-cut coast-down in 3rd from t = 0 (60 s). Closed loop on vehicleSpeed, engineSpeed and gear: 3 the thesis test in gears 2-6 (1300 s), 4 WLTC class 3b with PI speed driver and shift and lock-up schedules (1800 s), 5 launches at 30/60/90 % pedal (90 s), 6 tip-ins and tip-outs in 3rd and 5th (80 s), 7 coast-downs from 100 km/h (300 s)",
    author: "crankcheck",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: DefaultExperiment {
        start_time_s: 0.0,
        stop_time_s: 190.3,
        step_size_s: 0.1,
    },
    can_handle_variable_communication_step_size: true,
};

// Parameter.
pub const SCENARIO: u32 = 0;
// Outputs.
pub const TORQUE_REQUEST: u32 = 1;
pub const GEAR_REQUEST: u32 = 2;
pub const LOCKUP_COMMAND: u32 = 3;
// Inputs.
pub const VEHICLE_SPEED: u32 = 4;
pub const ENGINE_SPEED: u32 = 5;
pub const GEAR: u32 = 6;
// Outputs.
pub const PEDAL: u32 = 7;
pub const BRAKE_TORQUE: u32 = 8;

/// An output of the state only (no direct dependency on an input).
fn output(
    name: &str,
    vr: u32,
    ty: VarType,
    variability: Variability,
    description: &str,
) -> Variable {
    Variable::new(name, vr, ty, Causality::Output, variability, description).with_dependencies(&[])
}

/// The variable table, in modelDescription.xml order. The outputs are functions of the
/// state only: the inputs sampled at the start of a step act at its end.
pub fn table() -> Vec<Variable> {
    let start = START_INPUTS;
    vec![
        Variable::integer_parameter(
            "scenario",
            SCENARIO,
            1,
            "Built-in scenario: 1 = thesis test (3rd gear, lock-up closed; 250/300/350 N.m plateaus 1200-4000 rpm, full load to 5500 rpm, fuel-cut coast-down to 800 rpm; 190.3 s), 2 = fuel-cut coast-down in 3rd, 3 = thesis test in gears 2-6, 4 = WLTC class 3b, 5 = launches, 6 = tip-ins and tip-outs, 7 = coast-downs with downshifts",
        ),
        output(
            "torqueRequest",
            TORQUE_REQUEST,
            VarType::Real,
            Variability::Continuous,
            "Requested crankshaft torque (<= 0: fuel cut)",
        )
        .with_unit(Some("N.m")),
        output(
            "gearRequest",
            GEAR_REQUEST,
            VarType::Integer,
            Variability::Discrete,
            "Requested gear",
        ),
        output(
            "lockupCommand",
            LOCKUP_COMMAND,
            VarType::Boolean,
            Variability::Discrete,
            "Lock-up clutch command (true = closed)",
        ),
        Variable::real_input(
            "vehicleSpeed",
            VEHICLE_SPEED,
            start.vehicle_speed_m_s,
            Some("m/s"),
            "Vehicle speed (from the Driveline)",
        )
        .with_display_unit(Some("km/h")),
        Variable::real_input(
            "engineSpeed",
            ENGINE_SPEED,
            start.engine_speed_rad_s,
            Some("rad/s"),
            "Engine speed (from the Driveline)",
        )
        .with_display_unit(Some("rpm")),
        Variable::new(
            "gear",
            GEAR,
            VarType::Integer,
            Causality::Input,
            Variability::Discrete,
            "Engaged gear (from the Driveline)",
        )
        .with_start(Start::Integer(start.gear)),
        output(
            "pedal",
            PEDAL,
            VarType::Real,
            Variability::Continuous,
            "Accelerator pedal, 0..1",
        )
        .with_unit(Some("1")),
        output(
            "brakeTorque",
            BRAKE_TORQUE,
            VarType::Real,
            Variability::Continuous,
            "Brake torque, total at the wheels (>= 0)",
        )
        .with_unit(Some("N.m")),
    ]
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    #[test]
    fn the_committed_model_description_is_the_one_the_table_gives() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription/DriverScenario.xml");
        let result = crankcheck_fmi2_export::model_description::compare_with_file::<
            crate::DriverScenarioFmu,
        >(&super::INFO, &path);
        if let Err(message) = result {
            panic!("{message}");
        }
    }
}
