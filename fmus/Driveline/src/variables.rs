//! The Driveline FMU's interface: the variable table (value references, names, units, start
//! values, output dependencies) and the model's metadata ([`INFO`]).
//! `modelDescription/Driveline.xml` is written from them by `cargo xtask gen
//! model-descriptions`; a test fails while the committed file differs.

use crankcheck_fmi2_export::{
    Causality, DefaultExperiment, ModelInfo, Start, VarType, Variability, Variable,
};
use crankcheck_plant::driveline::DrivelineParams;

/// The model's metadata in modelDescription.xml.
pub const INFO: ModelInfo = ModelInfo {
    description: "Driveline, vehicle and wheel torque sensors of the demo car: torque converter with lock-up clutch, clutch-to-clutch shifts 1-8, physical losses; with the true internal torques and energies",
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
pub const TRUE_CRANKSHAFT_TORQUE: u32 = 0;
pub const GEAR_REQUEST: u32 = 1;
pub const LOCKUP_COMMAND: u32 = 2;
// Outputs.
pub const WHEEL_TORQUE_LEFT: u32 = 3;
pub const WHEEL_TORQUE_RIGHT: u32 = 4;
pub const ENGINE_SPEED: u32 = 5;
pub const TURBINE_SPEED: u32 = 6;
pub const GEARBOX_OUTPUT_SPEED: u32 = 7;
pub const GEAR: u32 = 8;
pub const OIL_TEMPERATURE: u32 = 9;
pub const LOCKUP_CLOSED: u32 = 10;
pub const VEHICLE_SPEED: u32 = 11;
pub const TRUE_ENGINE_ACCELERATION: u32 = 12;
pub const TRUE_OIL_PUMP_INPUT_TORQUE: u32 = 13;
pub const TRUE_OIL_PUMP_LOSS: u32 = 14;
pub const TRUE_GEARBOX_INPUT_TORQUE: u32 = 15;
pub const TRUE_GEARBOX_LOSS: u32 = 16;
pub const TRUE_GEARBOX_OUTPUT_TORQUE: u32 = 17;
pub const TRUE_WHEEL_TORQUE: u32 = 18;
pub const TRUE_TABLE_CLAMPED: u32 = 19;
// Parameters.
pub const SEED: u32 = 29;
pub const TABLE_GEARBOX_LOSS: u32 = 37;
pub const TABLE_OIL_PUMP_LOSS: u32 = 38;
// Added with the converter and the shifts.
pub const BRAKE_TORQUE: u32 = 61;
pub const SHIFT_PHASE: u32 = 62;
pub const TORQUE_INTERVENTION: u32 = 63;
pub const TRUE_CONVERTER_PUMP_TORQUE: u32 = 64;
pub const TRUE_CONVERTER_TURBINE_TORQUE: u32 = 65;
pub const TRUE_LOCKUP_CLUTCH_TORQUE: u32 = 66;
pub const TRUE_FINAL_DRIVE_LOSS: u32 = 67;
pub const TRUE_TURBINE_ACCELERATION: u32 = 68;
pub const TRUE_ENGINE_WORK: u32 = 69;
pub const TRUE_DISSIPATED_ENERGY: u32 = 70;
pub const TRUE_STORED_ENERGY: u32 = 71;
pub const UNIT_SEED: u32 = 82;
// The signals as a bus logger records them.
pub const CAN_ENGINE_SPEED: u32 = 87;
pub const CAN_TURBINE_SPEED: u32 = 88;
pub const CAN_GEARBOX_OUTPUT_SPEED: u32 = 89;
pub const CAN_GEAR: u32 = 90;
pub const CAN_LOCKUP_CLOSED: u32 = 91;
pub const CAN_OIL_TEMPERATURE: u32 = 92;

/// Start value of `trueCrankshaftTorque` [N·m] (scenario 1 starts with 20 N·m).
pub const START_CRANKSHAFT_TORQUE_NM: f64 = 20.0;
/// Start value of `gearRequest`.
pub const START_GEAR: i32 = 3;
/// Default table files under `resources/`.
pub const TABLE_FILES: [&str; 2] = ["gearbox_loss.csv", "oil_pump_loss.csv"];

/// The Real parameters: (value reference, name, unit, description).
pub const REAL_PARAMETERS: [(u32, &str, Option<&str>, &str); 37] = [
    (
        20,
        "truth.gearboxLossScale",
        Some("1"),
        "True gearbox losses (drag and mesh) = this x their physical model",
    ),
    (
        21,
        "truth.oilPumpLossScale",
        Some("1"),
        "True oil pump loss = this x its physical model",
    ),
    (
        22,
        "truth.inertiaScale",
        Some("1"),
        "Multiplies the engine, converter, gearbox and output inertias",
    ),
    (
        23,
        "accessoryTorque",
        Some("N.m"),
        "Unmodeled accessory load at the crankshaft (positive brakes the engine)",
    ),
    (
        24,
        "sensor.noiseStdDev",
        Some("N.m"),
        "Standard deviation of the Gaussian noise of each wheel torque sensor, one draw per sample",
    ),
    (
        25,
        "sensor.gainLeft",
        Some("1"),
        "Left sensor sensitivity: signal = gain x torque + offset + noise",
    ),
    (
        26,
        "sensor.gainRight",
        Some("1"),
        "Right sensor sensitivity (mounted inverted: signal = -gain x torque + offset + noise)",
    ),
    (27, "sensor.offsetLeft", Some("N.m"), "Left sensor offset"),
    (28, "sensor.offsetRight", Some("N.m"), "Right sensor offset"),
    (
        30,
        "initialVehicleSpeed",
        Some("m/s"),
        "Vehicle speed at the start (6.7 m/s = 1200 rpm in 3rd)",
    ),
    (
        31,
        "road.grade",
        Some("1"),
        "Road grade, rise over run (0.05 = 5 % uphill)",
    ),
    (32, "vehicleMass", Some("kg"), "Vehicle mass as tested"),
    (
        33,
        "initialOilTemperature",
        Some("K"),
        "Transmission oil temperature at the start",
    ),
    (
        34,
        "halfShaft.stiffness",
        Some("N.m/rad"),
        "Torsional stiffness of both half-shafts together",
    ),
    (
        35,
        "halfShaft.damping",
        Some("N.m.s/rad"),
        "Torsional damping of both half-shafts together",
    ),
    (
        36,
        "solver.maxStepSize",
        Some("s"),
        "Largest internal RK4 step (smaller where the half-shaft mode of the gear needs it, at most 0.5/omega); each communication step is cut into equal sub-steps",
    ),
    (39, "finalDriveRatio", Some("1"), "Final drive ratio"),
    (
        40,
        "finalDriveEfficiency",
        Some("1"),
        "Final drive efficiency (LossyGear rule)",
    ),
    (41, "gearRatio[1]", Some("1"), "Ratio of gear 1"),
    (42, "gearRatio[2]", Some("1"), "Ratio of gear 2"),
    (43, "gearRatio[3]", Some("1"), "Ratio of gear 3"),
    (44, "gearRatio[4]", Some("1"), "Ratio of gear 4"),
    (45, "gearRatio[5]", Some("1"), "Ratio of gear 5"),
    (46, "gearRatio[6]", Some("1"), "Ratio of gear 6"),
    (47, "gearRatio[7]", Some("1"), "Ratio of gear 7"),
    (48, "gearRatio[8]", Some("1"), "Ratio of gear 8"),
    (
        49,
        "inertia.engine",
        Some("kg.m2"),
        "Engine and flexplate inertia (nominal, before truth.inertiaScale)",
    ),
    (
        50,
        "inertia.converter",
        Some("kg.m2"),
        "Converter inertia (nominal)",
    ),
    (
        51,
        "inertia.gearbox",
        Some("kg.m2"),
        "Gearbox inertia referred to its input (nominal)",
    ),
    (
        52,
        "inertia.output",
        Some("kg.m2"),
        "Final drive, differential and half-shafts referred to the gearbox output (nominal)",
    ),
    (53, "inertia.wheel", Some("kg.m2"), "Each wheel and tyre"),
    (54, "tyreRadius", Some("m"), "Tyre rolling radius"),
    (
        55,
        "road.rollingCoefficient",
        Some("1"),
        "Rolling resistance coefficient",
    ),
    (
        56,
        "road.dragArea",
        Some("m2"),
        "Aerodynamic drag area Cd x A",
    ),
    (57, "road.airDensity", Some("kg/m3"), "Air density"),
    (
        58,
        "oil.ambientTemperature",
        Some("K"),
        "Temperature the oil cools towards",
    ),
    (
        59,
        "oil.heatCapacity",
        Some("J/K"),
        "Heat capacity of the oil and the transmission",
    ),
];

/// `oil.heatConductance` is the 38th Real parameter (kept apart to keep the table above short).
pub const HEAT_CONDUCTANCE: (u32, &str, Option<&str>, &str) = (
    60,
    "oil.heatConductance",
    Some("W/K"),
    "Heat conductance from the oil to ambient",
);

/// The Real parameters of the converter, the clutches and the shift control.
pub const CONTROL_PARAMETERS: [(u32, &str, Option<&str>, &str); 10] = [
    (
        72,
        "truth.finalDriveLossScale",
        Some("1"),
        "True final drive loss = this x its physical model",
    ),
    (
        73,
        "clutch.capacity",
        Some("N.m"),
        "Holding torque capacity of the engaged gear's clutches, at the gearbox input",
    ),
    (
        74,
        "shift.fillTime",
        Some("s"),
        "Shift: filling of the on-coming clutch before it carries torque",
    ),
    (
        75,
        "shift.torquePhaseTime",
        Some("s"),
        "Shift: torque phase of an upshift (capacity exchange), release of a downshift",
    ),
    (
        76,
        "shift.inertiaPhaseTime",
        Some("s"),
        "Shift: aimed duration of the speed synchronization (inertia phase)",
    ),
    (
        77,
        "shift.interventionShare",
        Some("1"),
        "Shift: share of the synchronization torque asked of the engine (torqueIntervention) in an upshift",
    ),
    (
        78,
        "shift.completionTime",
        Some("s"),
        "Shift: ramp of the on-coming clutch to its holding capacity",
    ),
    (
        79,
        "lockup.capacity",
        Some("N.m"),
        "Torque capacity of the fully applied lock-up clutch",
    ),
    (
        80,
        "lockup.engageTime",
        Some("s"),
        "Lock-up clutch capacity ramp 0 -> full on closing (slip-controlled engagement)",
    ),
    (
        81,
        "lockup.releaseTime",
        Some("s"),
        "Lock-up clutch capacity ramp full -> 0 on opening",
    ),
];

/// The Real parameters of the hub torque sensors' measurement effects.
pub const SENSOR_PARAMETERS: [(u32, &str, Option<&str>, &str); 4] = [
    (
        83,
        "sensor.bandwidth",
        Some("Hz"),
        "First-order bandwidth of each wheel torque sensor (0 = none)",
    ),
    (
        84,
        "sensor.rippleAmplitude",
        Some("N.m"),
        "Once-per-wheel-revolution ripple of each sensor, half of it twice per revolution too (0 = none)",
    ),
    (
        85,
        "sensor.offsetDrift",
        Some("N.m/K"),
        "Offset drift of each sensor with its temperature (oil.ambientTemperature) from 20 degC (0 = none)",
    ),
    (
        86,
        "sensor.sampleRate",
        Some("Hz"),
        "Data acquisition rate of the sensors: sample and hold, one noise draw per sample (0 = every internal step)",
    ),
];

/// The Real parameters of the bus signals (`can…` outputs).
pub const BUS_PARAMETERS: [(u32, &str, Option<&str>, &str); 5] = [
    (
        93,
        "can.cycle",
        Some("s"),
        "Frame cycle of the can... outputs (the oil temperature: 0.1 s); 0 = every internal step",
    ),
    (
        94,
        "can.jitter",
        Some("s"),
        "Half-width of the uniform jitter of each frame of the can... outputs",
    ),
    (
        95,
        "can.delay",
        Some("s"),
        "Transport delay of the can... outputs",
    ),
    (
        96,
        "can.speedResolution",
        Some("rad/s"),
        "Resolution of the can... speeds (0.25 rpm); 0 = none",
    ),
    (
        97,
        "speedSensor.timerResolution",
        Some("s"),
        "Capture timer of the toothed-wheel speed sensors behind the can... speeds; 0 = exact edge times",
    ),
];

/// Every Real parameter in value-reference order.
pub fn real_parameters()
-> impl Iterator<Item = (u32, &'static str, Option<&'static str>, &'static str)> {
    REAL_PARAMETERS
        .into_iter()
        .chain(std::iter::once(HEAT_CONDUCTANCE))
        .chain(CONTROL_PARAMETERS)
        .chain(SENSOR_PARAMETERS)
        .chain(BUS_PARAMETERS)
}

/// The field of `params` behind a Real parameter's value reference.
pub fn real_parameter(params: &mut DrivelineParams, vr: u32) -> Option<&mut f64> {
    Some(match vr {
        20 => &mut params.gearbox_loss_scale,
        21 => &mut params.oil_pump_loss_scale,
        22 => &mut params.inertia_scale,
        23 => &mut params.accessory_torque_nm,
        24 => &mut params.sensor.noise_std_dev_nm,
        25 => &mut params.sensor.gain_left,
        26 => &mut params.sensor.gain_right,
        27 => &mut params.sensor.offset_left_nm,
        28 => &mut params.sensor.offset_right_nm,
        30 => &mut params.initial_vehicle_speed_m_s,
        31 => &mut params.road_grade,
        32 => &mut params.vehicle_mass_kg,
        33 => &mut params.initial_oil_temperature_k,
        34 => &mut params.halfshaft_stiffness_nm_per_rad,
        35 => &mut params.halfshaft_damping_nms_per_rad,
        36 => &mut params.max_sub_step_s,
        39 => &mut params.final_drive_ratio,
        40 => &mut params.final_drive_efficiency,
        41..=48 => &mut params.gear_ratios[(vr - 41) as usize],
        49 => &mut params.engine_inertia_kgm2,
        50 => &mut params.converter_inertia_kgm2,
        51 => &mut params.gearbox_inertia_kgm2,
        52 => &mut params.output_inertia_kgm2,
        53 => &mut params.wheel_inertia_kgm2,
        54 => &mut params.tyre_radius_m,
        55 => &mut params.rolling_coefficient,
        56 => &mut params.drag_area_m2,
        57 => &mut params.air_density_kg_m3,
        58 => &mut params.ambient_temperature_k,
        59 => &mut params.oil_heat_capacity_j_per_k,
        60 => &mut params.oil_heat_conductance_w_per_k,
        72 => &mut params.final_drive_loss_scale,
        73 => &mut params.clutch_capacity_nm,
        74 => &mut params.shift.fill_time_s,
        75 => &mut params.shift.torque_phase_time_s,
        76 => &mut params.shift.inertia_phase_time_s,
        77 => &mut params.shift.intervention_share,
        78 => &mut params.shift.completion_time_s,
        79 => &mut params.lockup.capacity_nm,
        80 => &mut params.lockup.engage_time_s,
        81 => &mut params.lockup.release_time_s,
        83 => &mut params.sensor.bandwidth_hz,
        84 => &mut params.sensor.ripple_amplitude_nm,
        85 => &mut params.sensor.offset_drift_nm_per_k,
        86 => &mut params.sensor.sample_rate_hz,
        93 => &mut params.bus.cycle_s,
        94 => &mut params.bus.jitter_s,
        95 => &mut params.bus.delay_s,
        96 => &mut params.bus.speed_resolution_rad_s,
        97 => &mut params.bus.timer_resolution_s,
        _ => return None,
    })
}

/// The display unit of a unit: speeds in rpm, temperatures in °C.
fn display_unit(unit: Option<&str>) -> Option<&'static str> {
    match unit {
        Some("rad/s") => Some("rpm"),
        Some("K") => Some("degC"),
        _ => None,
    }
}

/// The inputs an output depends on at the same instant ([`has_direct_feedthrough`]).
fn dependencies(vr: u32) -> &'static [u32] {
    if has_direct_feedthrough(vr) {
        &[TRUE_CRANKSHAFT_TORQUE]
    } else {
        &[]
    }
}

fn output(name: &str, vr: u32, ty: VarType, unit: Option<&str>, description: &str) -> Variable {
    Variable::new(
        name,
        vr,
        ty,
        Causality::Output,
        Variability::Continuous,
        description,
    )
    .with_unit(unit)
    .with_display_unit(display_unit(unit))
    .with_dependencies(dependencies(vr))
}

fn discrete_output(name: &str, vr: u32, ty: VarType, description: &str) -> Variable {
    Variable::new(
        name,
        vr,
        ty,
        Causality::Output,
        Variability::Discrete,
        description,
    )
    .with_dependencies(dependencies(vr))
}

/// The table row of a Real parameter, its start value the default of `defaults`.
fn parameter_row(
    defaults: &mut DrivelineParams,
    (vr, name, unit, description): (u32, &str, Option<&str>, &str),
) -> Variable {
    let start = real_parameter(defaults, vr).map_or(f64::NAN, |x| *x);
    Variable::real_parameter(name, vr, start, unit, description)
        .with_display_unit(display_unit(unit))
}

/// The table, in modelDescription.xml order.
pub fn table() -> Vec<Variable> {
    let mut defaults = DrivelineParams::default();
    let mut rows = vec![
        Variable::real_input(
            "trueCrankshaftTorque",
            TRUE_CRANKSHAFT_TORQUE,
            START_CRANKSHAFT_TORQUE_NM,
            Some("N.m"),
            "True crankshaft torque produced by the engine, engine inertia excluded",
        ),
        Variable::new(
            "gearRequest",
            GEAR_REQUEST,
            VarType::Integer,
            Causality::Input,
            Variability::Discrete,
            "Requested gear 1-8: a change starts a clutch-to-clutch shift (others are ignored, with a warning)",
        )
        .with_start(Start::Integer(START_GEAR)),
        Variable::new(
            "lockupCommand",
            LOCKUP_COMMAND,
            VarType::Boolean,
            Causality::Input,
            Variability::Discrete,
            "Lock-up clutch command: true ramps its capacity up (it locks at zero slip), false ramps it down",
        )
        .with_start(Start::Boolean(true)),
        output(
            "wheelTorqueLeft",
            WHEEL_TORQUE_LEFT,
            VarType::Real,
            Some("N.m"),
            "Left wheel torque sensor signal (raw)",
        ),
        output(
            "wheelTorqueRight",
            WHEEL_TORQUE_RIGHT,
            VarType::Real,
            Some("N.m"),
            "Right wheel torque sensor signal (raw, mounted inverted)",
        ),
        output(
            "engineSpeed",
            ENGINE_SPEED,
            VarType::Real,
            Some("rad/s"),
            "Crankshaft = converter pump speed",
        ),
        output(
            "turbineSpeed",
            TURBINE_SPEED,
            VarType::Real,
            Some("rad/s"),
            "Converter turbine = gearbox input speed",
        ),
        output(
            "gearboxOutputSpeed",
            GEARBOX_OUTPUT_SPEED,
            VarType::Real,
            Some("rad/s"),
            "Gearbox output speed",
        ),
        discrete_output("gear", GEAR, VarType::Integer, "Engaged gear"),
        output(
            "oilTemperature",
            OIL_TEMPERATURE,
            VarType::Real,
            Some("K"),
            "Transmission oil temperature",
        ),
        discrete_output(
            "lockupClosed",
            LOCKUP_CLOSED,
            VarType::Boolean,
            "Lock-up clutch closed",
        ),
        output(
            "vehicleSpeed",
            VEHICLE_SPEED,
            VarType::Real,
            Some("m/s"),
            "Vehicle speed",
        ),
        output(
            "trueEngineAcceleration",
            TRUE_ENGINE_ACCELERATION,
            VarType::Real,
            Some("rad/s2"),
            "True engine angular acceleration",
        ),
        output(
            "trueOilPumpInputTorque",
            TRUE_OIL_PUMP_INPUT_TORQUE,
            VarType::Real,
            Some("N.m"),
            "True oil pump input-side torque (crankshaft torque minus accessory load and the engine + converter pump inertia)",
        ),
        output(
            "trueOilPumpLoss",
            TRUE_OIL_PUMP_LOSS,
            VarType::Real,
            Some("N.m"),
            "True oil pump loss",
        ),
        output(
            "trueGearboxInputTorque",
            TRUE_GEARBOX_INPUT_TORQUE,
            VarType::Real,
            Some("N.m"),
            "True gearbox input torque: converter turbine torque plus lock-up clutch torque",
        ),
        output(
            "trueGearboxLoss",
            TRUE_GEARBOX_LOSS,
            VarType::Real,
            Some("N.m"),
            "True gearbox loss, input-referred: drag (bearings, churning, open clutches) plus mesh losses",
        ),
        output(
            "trueGearboxOutputTorque",
            TRUE_GEARBOX_OUTPUT_TORQUE,
            VarType::Real,
            Some("N.m"),
            "True gearbox output torque",
        ),
        output(
            "trueWheelTorque",
            TRUE_WHEEL_TORQUE,
            VarType::Real,
            Some("N.m"),
            "True sum of both half-shaft torques",
        ),
        discrete_output(
            "trueTableClamped",
            TRUE_TABLE_CLAMPED,
            VarType::Boolean,
            "Always false: the losses are physical models, not tables (kept for existing connections)",
        ),
    ];
    for row in real_parameters().take(9) {
        rows.push(parameter_row(&mut defaults, row));
    }
    rows.push(Variable::integer_parameter(
        "seed",
        SEED,
        defaults.sensor.seed as i32,
        "Seed of the sensor noise (its 32-bit pattern seeds SplitMix64)",
    ));
    for row in real_parameters().skip(9).take(7) {
        rows.push(parameter_row(&mut defaults, row));
    }
    rows.push(Variable::string_parameter(
        "table.gearboxLoss",
        TABLE_GEARBOX_LOSS,
        TABLE_FILES[0],
        "Not used: the losses are physical models (kept so existing parameter sets load)",
    ));
    rows.push(Variable::string_parameter(
        "table.oilPumpLoss",
        TABLE_OIL_PUMP_LOSS,
        TABLE_FILES[1],
        "Not used: the oil pump loss is a physical model (kept so existing parameter sets load)",
    ));
    for row in real_parameters().skip(16).take(22) {
        rows.push(parameter_row(&mut defaults, row));
    }
    rows.push(Variable::real_input(
        "brakeTorque",
        BRAKE_TORQUE,
        0.0,
        Some("N.m"),
        "Brake torque, total at the wheels (>= 0, opposes the wheels' rotation)",
    ));
    rows.push(discrete_output(
        "shiftPhase",
        SHIFT_PHASE,
        VarType::Integer,
        "Gearbox control phase: 0 steady, 1 fill, 2 torque phase (release), 3 inertia phase (synchronization), 4 completion",
    ));
    for (name, vr, unit, description) in [
        (
            "torqueIntervention",
            TORQUE_INTERVENTION,
            "N.m",
            "Engine torque reduction the gearbox control requests during a shift (to EngineEcm)",
        ),
        (
            "trueConverterPumpTorque",
            TRUE_CONVERTER_PUMP_TORQUE,
            "N.m",
            "True hydraulic torque the converter pump absorbs",
        ),
        (
            "trueConverterTurbineTorque",
            TRUE_CONVERTER_TURBINE_TORQUE,
            "N.m",
            "True hydraulic torque the converter turbine delivers",
        ),
        (
            "trueLockupClutchTorque",
            TRUE_LOCKUP_CLUTCH_TORQUE,
            "N.m",
            "True torque through the lock-up clutch",
        ),
        (
            "trueFinalDriveLoss",
            TRUE_FINAL_DRIVE_LOSS,
            "N.m",
            "True final drive loss, referred to its input",
        ),
        (
            "trueTurbineAcceleration",
            TRUE_TURBINE_ACCELERATION,
            "rad/s2",
            "True turbine (gearbox input) angular acceleration",
        ),
        (
            "trueEngineWork",
            TRUE_ENGINE_WORK,
            "J",
            "Work of the crankshaft torque since the start",
        ),
        (
            "trueDissipatedEnergy",
            TRUE_DISSIPATED_ENERGY,
            "J",
            "Energy since the start into every loss, the brake, the accessory load and the road load",
        ),
        (
            "trueStoredEnergy",
            TRUE_STORED_ENERGY,
            "J",
            "Kinetic and elastic energy stored now (trueEngineWork - trueDissipatedEnergy - its change is 0)",
        ),
    ] {
        rows.push(output(name, vr, VarType::Real, Some(unit), description));
    }
    for row in real_parameters()
        .skip(38)
        .take(CONTROL_PARAMETERS.len() + SENSOR_PARAMETERS.len())
    {
        rows.push(parameter_row(&mut defaults, row));
    }
    rows.push(Variable::integer_parameter(
        "unitSeed",
        UNIT_SEED,
        0,
        "Unit-to-unit variation: 0 the nominal car, any other value draws one unit's losses, inertias, converter capacity and sensor gains and offsets (give EngineEcm the same value)",
    ));
    for (name, vr, unit, description) in [
        (
            "canEngineSpeed",
            CAN_ENGINE_SPEED,
            "rad/s",
            "Engine speed as on the CAN bus: crank toothed wheel (60 teeth), frame cycle, jitter, resolution, delay",
        ),
        (
            "canTurbineSpeed",
            CAN_TURBINE_SPEED,
            "rad/s",
            "Turbine speed as on the CAN bus (toothed wheel, 48 teeth)",
        ),
        (
            "canGearboxOutputSpeed",
            CAN_GEARBOX_OUTPUT_SPEED,
            "rad/s",
            "Gearbox output speed as on the CAN bus (toothed wheel, 48 teeth)",
        ),
        (
            "canOilTemperature",
            CAN_OIL_TEMPERATURE,
            "K",
            "Oil temperature as on the CAN bus (0.1 s cycle, 1 K resolution)",
        ),
    ] {
        rows.push(output(name, vr, VarType::Real, Some(unit), description));
    }
    rows.push(discrete_output(
        "canGear",
        CAN_GEAR,
        VarType::Integer,
        "Engaged gear as on the CAN bus (frame cycle, delay)",
    ));
    rows.push(discrete_output(
        "canLockupClosed",
        CAN_LOCKUP_CLOSED,
        VarType::Boolean,
        "Lock-up clutch locked, as on the CAN bus",
    ));
    for row in BUS_PARAMETERS {
        rows.push(parameter_row(&mut defaults, row));
    }
    rows
}

/// Outputs whose value depends directly on `trueCrankshaftTorque` at the same instant.
pub fn has_direct_feedthrough(vr: u32) -> bool {
    (TRUE_ENGINE_ACCELERATION..=TRUE_GEARBOX_OUTPUT_TORQUE).contains(&vr)
        || vr == TRUE_TABLE_CLAMPED
        || vr == TRUE_LOCKUP_CLUTCH_TORQUE
        || vr == TRUE_TURBINE_ACCELERATION
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    #[test]
    fn the_committed_model_description_is_the_one_the_table_gives() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../modelDescription/Driveline.xml");
        let result = crankcheck_fmi2_export::model_description::compare_with_file::<
            crate::DrivelineFmu,
        >(&super::INFO, &path);
        if let Err(message) = result {
            panic!("{message}");
        }
    }
}
