//! The DriverScenario FMU's interface: the variable table (value references, names, units,
//! start values, output dependencies) and the model's metadata ([`INFO`]).
//! `modelDescription/DriverScenario.xml` is written from them by `cargo xtask gen
//! model-descriptions`; a test fails while the committed file differs.

use crankcheck_fmi2_export::{
    Causality, DefaultExperiment, ModelInfo, VarType, Variability, Variable,
};

/// The model's metadata in modelDescription.xml.
pub const INFO: ModelInfo = ModelInfo {
    description: "Driver scenarios of the demo car as time schedules. Scenario 1, the thesis test (3rd gear, lock-up closed): 0 s cruise 20 N.m; 2.0 s 250 N.m plateau (1200-4000 rpm); 9.5 s full load to 5500 rpm; 12.5 s fuel cut, coast-down to 800 rpm; 63.9 s 60 N.m back to 1200 rpm; 69.9 s 300 N.m plateau; 76.1 s full load; 79.0 s fuel cut; 130.5 s 60 N.m; 136.4 s 350 N.m plateau; 141.8 s full load; 144.6 s fuel cut; end 196.3 s. Scenario 2: fuel-cut coast-down in 3rd from t = 0",
    author: "crankcheck",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: DefaultExperiment {
        start_time_s: 0.0,
        stop_time_s: 196.3,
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

/// The variable table, in modelDescription.xml order. The outputs are functions of time
/// only (there are no inputs).
pub fn table() -> Vec<Variable> {
    vec![
        Variable::integer_parameter(
            "scenario",
            SCENARIO,
            1,
            "Built-in scenario: 1 = thesis test (3rd gear, lock-up closed; 250/300/350 N.m plateaus 1200-4000 rpm, full load to 5500 rpm, fuel-cut coast-down to 800 rpm; 196.3 s), 2 = fuel-cut coast-down in 3rd",
        ),
        Variable::new(
            "torqueRequest",
            TORQUE_REQUEST,
            VarType::Real,
            Causality::Output,
            Variability::Continuous,
            "Requested crankshaft torque (<= 0: fuel cut)",
        )
        .with_unit(Some("N.m"))
        .with_dependencies(&[]),
        Variable::new(
            "gearRequest",
            GEAR_REQUEST,
            VarType::Integer,
            Causality::Output,
            Variability::Discrete,
            "Requested gear",
        )
        .with_dependencies(&[]),
        Variable::new(
            "lockupCommand",
            LOCKUP_COMMAND,
            VarType::Boolean,
            Causality::Output,
            Variability::Discrete,
            "Lock-up clutch command (true = closed)",
        )
        .with_dependencies(&[]),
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
