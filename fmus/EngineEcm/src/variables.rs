//! The EngineEcm FMU's interface: the variable table (value references, names, units, start
//! values, output dependencies) and the model's metadata ([`INFO`]).
//! `modelDescription/EngineEcm.xml` is written from them by `cargo xtask gen
//! model-descriptions`; a test fails while the committed file differs.

use crankcheck_fmi2_export::{
    Causality, DefaultExperiment, ModelInfo, VarType, Variability, Variable,
};
use crankcheck_plant::engine_ecm::EngineEcmParams;

/// The model's metadata in modelDescription.xml.
pub const INFO: ModelInfo = ModelInfo {
    description: "Engine and ECM of the demo car: true crankshaft torque (first-order lag, full load, fuel-cut drag) and the ECM's modeled torque (gain error, offset, VVT step, CAN delay)",
    author: "crankcheck",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: DefaultExperiment {
        start_time_s: 0.0,
        stop_time_s: 20.0,
        step_size_s: 0.01,
    },
    can_handle_variable_communication_step_size: true,
};

// Inputs.
pub const TORQUE_REQUEST: u32 = 0;
pub const ENGINE_SPEED: u32 = 1;
// Outputs.
pub const TRUE_CRANKSHAFT_TORQUE: u32 = 2;
pub const REFERENCE_TORQUE: u32 = 3;

/// Start value of `engineSpeed` [rad/s]: 1200 rpm.
pub const START_ENGINE_SPEED_RAD_S: f64 = 125.66370614359172;
/// Start value of `torqueRequest` [N·m].
pub const START_TORQUE_REQUEST_NM: f64 = 20.0;

/// The Real parameters: (value reference, name, unit, description).
pub const PARAMETERS: [(u32, &str, &str, &str); 6] = [
    (
        4,
        "ecm.gainError",
        "1",
        "Relative gain error of the ECM's modeled torque (fired)",
    ),
    (
        5,
        "ecm.offset",
        "N.m",
        "Offset of the ECM's modeled torque (fired)",
    ),
    (
        6,
        "ecm.vvtStep",
        "N.m",
        "Model error +vvtStep below ecm.vvtSpeed and -vvtStep at or above it (fired)",
    ),
    (
        7,
        "ecm.vvtSpeed",
        "rad/s",
        "Engine speed of the variable valve timing switch",
    ),
    (
        8,
        "ecm.canDelay",
        "s",
        "CAN transport delay of referenceTorque",
    ),
    (
        9,
        "engine.timeConstant",
        "s",
        "Time constant of the engine torque's first-order lag",
    ),
];

/// The field of `params` behind a Real parameter's value reference.
pub fn parameter(params: &mut EngineEcmParams, vr: u32) -> Option<&mut f64> {
    Some(match vr {
        4 => &mut params.gain_error,
        5 => &mut params.offset_nm,
        6 => &mut params.vvt_step_nm,
        7 => &mut params.vvt_speed_rad_s,
        8 => &mut params.can_delay_s,
        9 => &mut params.time_constant_s,
        _ => return None,
    })
}

/// The display unit of a unit: speeds in rpm.
fn display_unit(unit: &str) -> Option<&'static str> {
    (unit == "rad/s").then_some("rpm")
}

/// The variable table, in modelDescription.xml order. Both outputs are functions of the
/// state only: no dependencies on the inputs.
pub fn table() -> Vec<Variable> {
    let mut defaults = EngineEcmParams::default();
    let mut rows = vec![
        Variable::real_input(
            "torqueRequest",
            TORQUE_REQUEST,
            START_TORQUE_REQUEST_NM,
            Some("N.m"),
            "Requested crankshaft torque; <= 0 means fuel cut",
        ),
        Variable::real_input(
            "engineSpeed",
            ENGINE_SPEED,
            START_ENGINE_SPEED_RAD_S,
            Some("rad/s"),
            "Engine speed",
        )
        .with_display_unit(Some("rpm")),
        Variable::new(
            "trueCrankshaftTorque",
            TRUE_CRANKSHAFT_TORQUE,
            VarType::Real,
            Causality::Output,
            Variability::Continuous,
            "Torque produced at the crankshaft, engine inertia excluded (the truth)",
        )
        .with_unit(Some("N.m"))
        .with_dependencies(&[]),
        Variable::new(
            "referenceTorque",
            REFERENCE_TORQUE,
            VarType::Real,
            Causality::Output,
            Variability::Continuous,
            "ECM modeled actual crankshaft torque, after the CAN delay",
        )
        .with_unit(Some("N.m"))
        .with_dependencies(&[]),
    ];
    for (vr, name, unit, description) in PARAMETERS {
        let start = parameter(&mut defaults, vr).map_or(f64::NAN, |x| *x);
        rows.push(
            Variable::real_parameter(name, vr, start, Some(unit), description)
                .with_display_unit(display_unit(unit)),
        );
    }
    rows
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    #[test]
    fn the_committed_model_description_is_the_one_the_table_gives() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription/EngineEcm.xml");
        let result = crankcheck_fmi2_export::model_description::compare_with_file::<
            crate::EngineEcmFmu,
        >(&super::INFO, &path);
        if let Err(message) = result {
            panic!("{message}");
        }
    }
}
