//! The interface of `CrankshaftTorqueDVM`: the variable table (names, value references,
//! types, causality, units, start values, output dependencies) and the model's metadata
//! ([`INFO`]). `modelDescription/CrankshaftTorqueDVM.xml` is written from them by `cargo xtask
//! gen model-descriptions`; a test fails while the committed file differs.
//!
//! Value references: inputs 1–9, outputs 100–118, parameters 200–234 (unique across types).

use crankcheck::params::{ChainParameters, GEAR_COUNT};
use crankcheck_fmi2_export::{
    Causality, DefaultExperiment, ModelInfo, Start, VarType, Variability, Variable,
};

/// The model's metadata in modelDescription.xml.
pub const INFO: ModelInfo = ModelInfo {
    description: "Torque design verification method: wheel torque sensors walked back through the driveline to a processed crankshaft torque, compared with the ECM's modeled torque (causal form)",
    author: "crankcheck",
    version: env!("CARGO_PKG_VERSION"),
    default_experiment: DefaultExperiment {
        start_time_s: 0.0,
        stop_time_s: 10.0,
        step_size_s: 0.01,
    },
    can_handle_variable_communication_step_size: true,
};

// Inputs.
pub const WHEEL_TORQUE_LEFT: u32 = 1;
pub const WHEEL_TORQUE_RIGHT: u32 = 2;
pub const ENGINE_SPEED: u32 = 3;
pub const TURBINE_SPEED: u32 = 4;
pub const GEARBOX_OUTPUT_SPEED: u32 = 5;
pub const OIL_TEMPERATURE: u32 = 6;
pub const REFERENCE_TORQUE: u32 = 7;
pub const GEAR: u32 = 8;
pub const LOCKUP_CLOSED: u32 = 9;

// Outputs.
pub const CRANKSHAFT_TORQUE: u32 = 100;
pub const TORQUE_WHEEL_SUM: u32 = 101;
pub const TORQUE_GEARBOX_OUTPUT: u32 = 102;
pub const TORQUE_GEARBOX_INPUT: u32 = 103;
pub const TORQUE_CONVERTER_EFFICIENCY: u32 = 104;
pub const TORQUE_OIL_PUMP: u32 = 105;
pub const TORQUE_CONVERTER: u32 = 106;
/// `crankshaftTorqueVariant[1]`; [2..4] follow.
pub const VARIANT_1: u32 = 107;
pub const REFERENCE_TORQUE_FILTERED: u32 = 111;
pub const DEVIATION: u32 = 112;
pub const RELATIVE_DEVIATION: u32 = 113;
pub const WITHIN_TOLERANCE: u32 = 114;
pub const EVALUATION_VALID: u32 = 115;
pub const TABLE_CLAMPED: u32 = 116;
pub const INPUT_VALID: u32 = 117;
pub const GEARBOX_LOSS_ITERATIONS: u32 = 118;

// Parameters.
pub const WHEEL_SIGN_LEFT: u32 = 200;
pub const WHEEL_SIGN_RIGHT: u32 = 201;
pub const WHEEL_GAIN_LEFT: u32 = 202;
pub const WHEEL_GAIN_RIGHT: u32 = 203;
pub const WHEEL_OFFSET_LEFT: u32 = 204;
pub const WHEEL_OFFSET_RIGHT: u32 = 205;
pub const FINAL_DRIVE_RATIO: u32 = 206;
pub const FINAL_DRIVE_EFFICIENCY: u32 = 207;
/// `gearRatio[1]`; [2..8] follow.
pub const GEAR_RATIO_1: u32 = 208;
pub const INERTIA_OUTPUT: u32 = 216;
pub const INERTIA_GEARBOX: u32 = 217;
pub const INERTIA_CONVERTER: u32 = 218;
pub const INERTIA_ENGINE: u32 = 219;
pub const FILTER_ORDER: u32 = 220;
pub const FILTER_CUTOFF: u32 = 221;
pub const LOSS_MAX_ITERATIONS: u32 = 222;
pub const LOSS_TOLERANCE: u32 = 223;
pub const TOLERANCE: u32 = 224;
pub const REFERENCE_DELAY: u32 = 225;
pub const GATE_GEAR: u32 = 226;
pub const GATE_MIN_OIL_TEMPERATURE: u32 = 227;
pub const COMPENSATE_ENGINE_INERTIA: u32 = 228;
pub const COMPENSATE_RESIDUAL_LOSS: u32 = 229;
pub const TABLE_GEARBOX_LOSS: u32 = 230;
pub const TABLE_OIL_PUMP_LOSS: u32 = 231;
pub const TABLE_CONVERTER: u32 = 232;
pub const TABLE_RESIDUAL_LOSS: u32 = 233;
pub const TOLERANCE_ABSOLUTE: u32 = 234;

/// Every input: each output depends on all of them at the same instant.
pub const INPUTS: [u32; 9] = [
    WHEEL_TORQUE_LEFT,
    WHEEL_TORQUE_RIGHT,
    ENGINE_SPEED,
    TURBINE_SPEED,
    GEARBOX_OUTPUT_SPEED,
    OIL_TEMPERATURE,
    REFERENCE_TORQUE,
    GEAR,
    LOCKUP_CLOSED,
];

/// Start values of the Real inputs, in value-reference order 1–7.
pub const REAL_INPUT_STARTS: [f64; 7] = [0.0, 0.0, 0.0, 0.0, 0.0, 353.15, 0.0];
/// Start of `gear`.
pub const GEAR_START: i32 = 3;
/// Start of `lockupClosed`.
pub const LOCKUP_START: bool = true;
/// Default table file names under `resources/` (the demo vehicle's), in value-reference order.
pub const TABLE_FILES: [&str; 4] = [
    "gearbox_loss.csv",
    "oil_pump_loss.csv",
    "converter.csv",
    "residual_loss.csv",
];
/// Names of the table parameters, in value-reference order.
pub const TABLE_NAMES: [&str; 4] = [
    "table.gearboxLoss",
    "table.oilPumpLoss",
    "table.converter",
    "table.residualLoss",
];

/// The Real parameter behind `vr`, as a mutable slot of the parameter set.
pub fn real_parameter(p: &mut ChainParameters, vr: u32) -> Option<&mut f64> {
    Some(match vr {
        WHEEL_SIGN_LEFT => &mut p.wheel.sign_left,
        WHEEL_SIGN_RIGHT => &mut p.wheel.sign_right,
        WHEEL_GAIN_LEFT => &mut p.wheel.gain_left,
        WHEEL_GAIN_RIGHT => &mut p.wheel.gain_right,
        WHEEL_OFFSET_LEFT => &mut p.wheel.offset_left_nm,
        WHEEL_OFFSET_RIGHT => &mut p.wheel.offset_right_nm,
        FINAL_DRIVE_RATIO => &mut p.final_drive_ratio,
        FINAL_DRIVE_EFFICIENCY => &mut p.final_drive_efficiency,
        vr if (GEAR_RATIO_1..GEAR_RATIO_1 + GEAR_COUNT as u32).contains(&vr) => {
            &mut p.gear_ratios[(vr - GEAR_RATIO_1) as usize]
        }
        INERTIA_OUTPUT => &mut p.inertia.output_kgm2,
        INERTIA_GEARBOX => &mut p.inertia.gearbox_kgm2,
        INERTIA_CONVERTER => &mut p.inertia.converter_kgm2,
        INERTIA_ENGINE => &mut p.inertia.engine_kgm2,
        FILTER_CUTOFF => &mut p.filter.cutoff_hz,
        LOSS_TOLERANCE => &mut p.loss_iteration.tolerance_nm,
        TOLERANCE => &mut p.tolerance,
        TOLERANCE_ABSOLUTE => &mut p.tolerance_absolute_nm,
        REFERENCE_DELAY => &mut p.reference_delay_s,
        GATE_MIN_OIL_TEMPERATURE => &mut p.gate.min_oil_temperature_k,
        _ => return None,
    })
}

/// Value references of every Real parameter, in table order.
pub fn real_parameter_references() -> Vec<u32> {
    let mut list = vec![
        WHEEL_SIGN_LEFT,
        WHEEL_SIGN_RIGHT,
        WHEEL_GAIN_LEFT,
        WHEEL_GAIN_RIGHT,
        WHEEL_OFFSET_LEFT,
        WHEEL_OFFSET_RIGHT,
        FINAL_DRIVE_RATIO,
        FINAL_DRIVE_EFFICIENCY,
    ];
    list.extend((0..GEAR_COUNT as u32).map(|i| GEAR_RATIO_1 + i));
    list.extend([
        INERTIA_OUTPUT,
        INERTIA_GEARBOX,
        INERTIA_CONVERTER,
        INERTIA_ENGINE,
        FILTER_CUTOFF,
        LOSS_TOLERANCE,
        TOLERANCE,
        TOLERANCE_ABSOLUTE,
        REFERENCE_DELAY,
        GATE_MIN_OIL_TEMPERATURE,
    ]);
    list
}

/// The display unit of a unit: speeds in rpm, temperatures in °C.
fn display_unit(unit: Option<&str>) -> Option<&'static str> {
    match unit {
        Some("rad/s") => Some("rpm"),
        Some("K") => Some("degC"),
        _ => None,
    }
}

fn real_input(name: &str, vr: u32, start: f64, unit: Option<&str>, description: &str) -> Variable {
    Variable::real_input(name, vr, start, unit, description).with_display_unit(display_unit(unit))
}

fn output(name: &str, vr: u32, ty: VarType, unit: Option<&str>, description: &str) -> Variable {
    let variability = if ty == VarType::Real {
        Variability::Continuous
    } else {
        Variability::Discrete
    };
    Variable::new(name, vr, ty, Causality::Output, variability, description)
        .with_unit(unit)
        .with_dependencies(&INPUTS)
}

fn discrete_input(name: &str, vr: u32, ty: VarType, start: Start, description: &str) -> Variable {
    Variable::new(
        name,
        vr,
        ty,
        Causality::Input,
        Variability::Discrete,
        description,
    )
    .with_start(start)
}

/// The variable table, in modelDescription order: inputs, outputs, parameters.
pub fn table() -> Vec<Variable> {
    let d = ChainParameters::default();
    let mut defaults = d.clone();
    let mut real = |name: &str, vr: u32, unit: Option<&str>, description: &str| {
        let start = real_parameter(&mut defaults, vr).map_or(f64::NAN, |v| *v);
        Variable::real_parameter(name, vr, start, unit, description)
            .with_display_unit(display_unit(unit))
    };
    let s = REAL_INPUT_STARTS;
    let nm = Some("N.m");
    let rad_s = Some("rad/s");
    let mut v = vec![
        real_input(
            "wheelTorqueLeft",
            WHEEL_TORQUE_LEFT,
            s[0],
            nm,
            "Raw left wheel torque sensor signal",
        ),
        real_input(
            "wheelTorqueRight",
            WHEEL_TORQUE_RIGHT,
            s[1],
            nm,
            "Raw right wheel torque sensor signal",
        ),
        real_input(
            "engineSpeed",
            ENGINE_SPEED,
            s[2],
            rad_s,
            "Engine speed (crankshaft = converter pump)",
        ),
        real_input(
            "turbineSpeed",
            TURBINE_SPEED,
            s[3],
            rad_s,
            "Converter turbine speed = gearbox input speed",
        ),
        real_input(
            "gearboxOutputSpeed",
            GEARBOX_OUTPUT_SPEED,
            s[4],
            rad_s,
            "Gearbox output shaft speed",
        ),
        real_input(
            "oilTemperature",
            OIL_TEMPERATURE,
            s[5],
            Some("K"),
            "Transmission oil temperature",
        ),
        real_input(
            "referenceTorque",
            REFERENCE_TORQUE,
            s[6],
            nm,
            "ECM modeled actual crankshaft torque",
        ),
        discrete_input(
            "gear",
            GEAR,
            VarType::Integer,
            Start::Integer(GEAR_START),
            "Engaged gear: 0 neutral, -1 reverse",
        ),
        discrete_input(
            "lockupClosed",
            LOCKUP_CLOSED,
            VarType::Boolean,
            Start::Boolean(LOCKUP_START),
            "Lock-up clutch closed",
        ),
        output(
            "crankshaftTorque",
            CRANKSHAFT_TORQUE,
            VarType::Real,
            nm,
            "Processed crankshaft torque (stages switched by compensateEngineInertia and compensateResidualLoss)",
        ),
        output(
            "torque.wheelSum",
            TORQUE_WHEEL_SUM,
            VarType::Real,
            nm,
            "Filtered conditioned wheel torque sum (stages 0-1)",
        ),
        output(
            "torque.gearboxOutput",
            TORQUE_GEARBOX_OUTPUT,
            VarType::Real,
            nm,
            "Gearbox output torque after final drive and output inertia (stage 3)",
        ),
        output(
            "torque.gearboxInput",
            TORQUE_GEARBOX_INPUT,
            VarType::Real,
            nm,
            "Gearbox input torque after loss and gearbox inertia (stages 4-5)",
        ),
        output(
            "torque.converterEfficiency",
            TORQUE_CONVERTER_EFFICIENCY,
            VarType::Real,
            nm,
            "Torque after the converter factor F(SR) (stage 6)",
        ),
        output(
            "torque.oilPump",
            TORQUE_OIL_PUMP,
            VarType::Real,
            nm,
            "Torque after the oil pump loss (stage 7)",
        ),
        output(
            "torque.converter",
            TORQUE_CONVERTER,
            VarType::Real,
            nm,
            "Torque after the converter inertia (stage 8)",
        ),
    ];
    let variant_descriptions = [
        "Crankshaft torque without engine inertia and without residual loss",
        "Crankshaft torque without engine inertia, with residual loss",
        "Crankshaft torque with engine inertia, without residual loss",
        "Crankshaft torque with engine inertia and residual loss",
    ];
    for (i, description) in variant_descriptions.iter().enumerate() {
        v.push(output(
            &format!("crankshaftTorqueVariant[{}]", i + 1),
            VARIANT_1 + i as u32,
            VarType::Real,
            nm,
            description,
        ));
    }
    v.extend([
        output(
            "referenceTorqueFiltered",
            REFERENCE_TORQUE_FILTERED,
            VarType::Real,
            nm,
            "Reference torque through the same filter and referenceDelay",
        ),
        output(
            "deviation",
            DEVIATION,
            VarType::Real,
            nm,
            "crankshaftTorque - referenceTorqueFiltered",
        ),
        output(
            "relativeDeviation",
            RELATIVE_DEVIATION,
            VarType::Real,
            Some("1"),
            "deviation / max(|referenceTorqueFiltered|, 1 N.m)",
        ),
        output(
            "withinTolerance",
            WITHIN_TOLERANCE,
            VarType::Boolean,
            None,
            "|deviation| <= max(tolerance*|referenceTorqueFiltered|, toleranceAbsolute)",
        ),
        output(
            "evaluationValid",
            EVALUATION_VALID,
            VarType::Boolean,
            None,
            "Evaluation gate: gear, lock-up closed, oil warm, no recent shift",
        ),
        output(
            "tableClamped",
            TABLE_CLAMPED,
            VarType::Boolean,
            None,
            "A table lookup of this step was clamped at its axes",
        ),
        output(
            "inputValid",
            INPUT_VALID,
            VarType::Boolean,
            None,
            "Every real input of this step was finite (else the last valid value is held)",
        ),
        output(
            "gearboxLossIterations",
            GEARBOX_LOSS_ITERATIONS,
            VarType::Integer,
            None,
            "Fixed-point iterations of the gearbox loss inversion this step",
        ),
        real(
            "wheelSign.left",
            WHEEL_SIGN_LEFT,
            None,
            "Sign of the left wheel torque in the sum",
        ),
        real(
            "wheelSign.right",
            WHEEL_SIGN_RIGHT,
            None,
            "Sign of the right wheel torque in the sum (-1: inverted sensor)",
        ),
        real(
            "wheelGain.left",
            WHEEL_GAIN_LEFT,
            None,
            "Gain of the left wheel torque sensor",
        ),
        real(
            "wheelGain.right",
            WHEEL_GAIN_RIGHT,
            None,
            "Gain of the right wheel torque sensor",
        ),
        real(
            "wheelOffset.left",
            WHEEL_OFFSET_LEFT,
            nm,
            "Offset of the left wheel torque sensor (subtracted before the gain)",
        ),
        real(
            "wheelOffset.right",
            WHEEL_OFFSET_RIGHT,
            nm,
            "Offset of the right wheel torque sensor (subtracted before the gain)",
        ),
        real(
            "finalDriveRatio",
            FINAL_DRIVE_RATIO,
            None,
            "Final drive ratio (> 0)",
        ),
        real(
            "finalDriveEfficiency",
            FINAL_DRIVE_EFFICIENCY,
            None,
            "Final drive efficiency (0 < eta <= 1)",
        ),
    ]);
    for i in 0..GEAR_COUNT {
        v.push(real(
            &format!("gearRatio[{}]", i + 1),
            GEAR_RATIO_1 + i as u32,
            None,
            &format!("Ratio of gear {} (> 0)", i + 1),
        ));
    }
    v.extend([
        real(
            "inertia.output",
            INERTIA_OUTPUT,
            Some("kg.m2"),
            "Inertia between gearbox output and sensors, referred to the gearbox output",
        ),
        real(
            "inertia.gearbox",
            INERTIA_GEARBOX,
            Some("kg.m2"),
            "Gearbox inertia referred to its input shaft",
        ),
        real(
            "inertia.converter",
            INERTIA_CONVERTER,
            Some("kg.m2"),
            "Torque converter inertia",
        ),
        real(
            "inertia.engine",
            INERTIA_ENGINE,
            Some("kg.m2"),
            "Engine and flexplate inertia",
        ),
        Variable::integer_parameter(
            "filter.order",
            FILTER_ORDER,
            d.filter.order as i32,
            "Butterworth low-pass order (>= 1)",
        ),
        real(
            "filter.cutoffFrequency",
            FILTER_CUTOFF,
            Some("Hz"),
            "Butterworth low-pass cutoff (below the Nyquist frequency of the step)",
        ),
        Variable::integer_parameter(
            "lossIteration.maxIterations",
            LOSS_MAX_ITERATIONS,
            d.loss_iteration.max_iterations as i32,
            "Maximum fixed-point iterations of the loss inversions",
        ),
        real(
            "lossIteration.tolerance",
            LOSS_TOLERANCE,
            nm,
            "Convergence tolerance of the loss inversions",
        ),
        real(
            "tolerance",
            TOLERANCE,
            Some("1"),
            "Relative tolerance band of the comparison",
        ),
        real(
            "toleranceAbsolute",
            TOLERANCE_ABSOLUTE,
            nm,
            "Smallest half-width of the tolerance band (band = max(tolerance*|reference|, toleranceAbsolute))",
        ),
        real(
            "referenceDelay",
            REFERENCE_DELAY,
            Some("s"),
            "Delay applied to the filtered reference torque",
        ),
        Variable::integer_parameter(
            "gate.gear",
            GATE_GEAR,
            d.gate.gear,
            "Gear evaluated by the gate",
        ),
        real(
            "gate.minOilTemperature",
            GATE_MIN_OIL_TEMPERATURE,
            Some("K"),
            "Minimum oil temperature of the gate",
        ),
        Variable::boolean_parameter(
            "compensateEngineInertia",
            COMPENSATE_ENGINE_INERTIA,
            d.compensate_engine_inertia,
            "Stage 10 (engine inertia) on for crankshaftTorque",
        ),
        Variable::boolean_parameter(
            "compensateResidualLoss",
            COMPENSATE_RESIDUAL_LOSS,
            d.compensate_residual_loss,
            "Stage 9 (residual loss) on for crankshaftTorque",
        ),
    ]);
    let table_descriptions = [
        "Gearbox loss table file under resources/ (gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm)",
        "Oil pump loss table file under resources/ (gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm)",
        "Converter factor table file under resources/ (speed_ratio,factor)",
        "Residual loss table file under resources/ (speed_rpm,residual_Nm)",
    ];
    for i in 0..4 {
        v.push(Variable::string_parameter(
            TABLE_NAMES[i],
            TABLE_GEARBOX_LOSS + i as u32,
            TABLE_FILES[i],
            table_descriptions[i],
        ));
    }
    v
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    #[test]
    fn the_committed_model_description_is_the_one_the_table_gives() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../modelDescription/CrankshaftTorqueDVM.xml");
        let result = crankcheck_fmi2_export::model_description::compare_with_file::<crate::Dvm>(
            &super::INFO,
            &path,
        );
        if let Err(message) = result {
            panic!("{message}");
        }
    }
}
