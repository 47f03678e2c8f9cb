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
    description: "Engine and ECM of the demo car: true crankshaft torque (first-order lag, full load, fuel-cut drag, spark intervention) and the ECM's modeled torque (gain error, offset, VVT step, friction-model error, model lag, intervention error, CAN cycle, resolution and delay)",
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
pub const TORQUE_INTERVENTION: u32 = 10;
// Outputs.
pub const TRUE_CRANKSHAFT_TORQUE: u32 = 2;
pub const REFERENCE_TORQUE: u32 = 3;
// The Integer parameter.
pub const SEED: u32 = 19;
pub const UNIT_SEED: u32 = 20;

/// Start value of `engineSpeed` [rad/s]: 1200 rpm.
pub const START_ENGINE_SPEED_RAD_S: f64 = 125.66370614359172;
/// Start value of `torqueRequest` [N·m].
pub const START_TORQUE_REQUEST_NM: f64 = 20.0;
/// Start value of `torqueIntervention` [N·m].
pub const START_TORQUE_INTERVENTION_NM: f64 = 0.0;

/// The Real parameters: (value reference, name, unit, description).
pub const PARAMETERS: [(u32, &str, &str, &str); 14] = [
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
        "Time constant of the engine torque's first-order lag (air path)",
    ),
    (
        11,
        "ecm.frictionError",
        "N.m",
        "Error of the ECM's friction model (fired and in fuel cut; positive: friction underestimated)",
    ),
    (
        12,
        "ecm.frictionErrorSlope",
        "N.m.s/rad",
        "Speed slope of the friction model's error (1 N.m per 1000 rpm = 0.0095493 N.m.s/rad)",
    ),
    (
        13,
        "ecm.modelTimeConstant",
        "s",
        "Time constant of the ECM's own model of the torque build-up; 0 = engine.timeConstant",
    ),
    (
        14,
        "ecm.interventionError",
        "1",
        "Relative error of the ECM's model of the spark intervention's torque reduction",
    ),
    (
        15,
        "engine.interventionTimeConstant",
        "s",
        "Time constant of the spark retard's torque reduction; 0 = at once",
    ),
    (
        16,
        "ecm.canCycle",
        "s",
        "CAN frame cycle of referenceTorque",
    ),
    (
        17,
        "ecm.canResolution",
        "N.m",
        "CAN resolution of referenceTorque; 0 = not quantized",
    ),
    (
        18,
        "ecm.canJitter",
        "s",
        "Half-width of the uniform CAN frame jitter of referenceTorque (below half the cycle)",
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
        11 => &mut params.friction_error_nm,
        12 => &mut params.friction_error_slope_nm_s_per_rad,
        13 => &mut params.model_time_constant_s,
        14 => &mut params.intervention_error,
        15 => &mut params.intervention_time_constant_s,
        16 => &mut params.can_cycle_s,
        17 => &mut params.can_resolution_nm,
        18 => &mut params.can_jitter_s,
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
        Variable::real_input(
            "torqueIntervention",
            TORQUE_INTERVENTION,
            START_TORQUE_INTERVENTION_NM,
            Some("N.m"),
            "Torque reduction the gearbox control requests during a shift's inertia phase; >= 0",
        ),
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
            "ECM modeled actual crankshaft torque, as the CAN bus carries it (cycle, resolution, delay)",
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
    rows.push(Variable::integer_parameter(
        "seed",
        SEED,
        defaults.seed as i32,
        "Seed of the CAN jitter (its 32-bit pattern gives the channel-0 seed)",
    ));
    rows.push(Variable::integer_parameter(
        "unitSeed",
        UNIT_SEED,
        0,
        "Unit-to-unit variation: 0 the nominal car, any other value draws one unit's ECM gain, offset and friction-model error (give the Driveline the same value)",
    ));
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
