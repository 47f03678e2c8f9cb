//! The plant against the DVM's chain library (`crankcheck`): the same vehicle data (ratios,
//! inertias), both table readers alike, and the DVM, with the demo vehicle's tables (measured
//! from the plant by the simulated rig), run on the plant's measurements.

use crankcheck::chain::{ChainOutputs, FilterMode, RawSample, Tables, run_offline};
use crankcheck::params::ChainParameters;
use crankcheck::table::LossMap;
use crankcheck_plant::coupled;
use crankcheck_plant::driveline::{DrivelineParams, SensorParams};
use crankcheck_plant::engine_ecm::EngineEcmParams;
use crankcheck_plant::vehicle_data as vd;

#[test]
fn plant_defaults_are_the_dvm_nominal_parameters() {
    let chain = ChainParameters::default();
    let plant = DrivelineParams::default();
    assert_eq!(plant.gear_ratios, chain.gear_ratios);
    assert_eq!(plant.final_drive_ratio, chain.final_drive_ratio);
    assert_eq!(plant.final_drive_efficiency, chain.final_drive_efficiency);
    assert_eq!(plant.engine_inertia_kgm2, chain.inertia.engine_kgm2);
    assert_eq!(plant.converter_inertia_kgm2, chain.inertia.converter_kgm2);
    assert_eq!(plant.gearbox_inertia_kgm2, chain.inertia.gearbox_kgm2);
    assert_eq!(plant.output_inertia_kgm2, chain.inertia.output_kgm2);
}

#[test]
fn plant_and_chain_read_the_same_tables_alike() {
    let text = vd::gearbox_loss_csv();
    let chain = LossMap::from_csv("gearbox_loss.csv", &text).unwrap();
    let plant = crankcheck_plant::table::LossTable::parse(&text, "gearbox_loss.csv").unwrap();
    // A deterministic scatter over (and beyond) the grid: both implementations interpolate
    // multilinearly and clamp.
    let mut x: u64 = 12345;
    let mut next = || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..2000 {
        let gear = 1 + (next() * 8.0) as i32;
        let theta = 280.0 + next() * 130.0;
        let omega = -20.0 + next() * 780.0;
        let tau = -260.0 + next() * 820.0;
        let a = chain.lookup(gear, theta, omega, tau).unwrap();
        let b = plant.lookup(gear, theta, omega, tau).unwrap();
        assert!(
            (a.value - b.value_nm).abs() < 1e-9,
            "{gear} {theta} {omega} {tau}: {a:?} {b:?}"
        );
        assert_eq!(a.clamped, b.clamped);
    }
}

fn dvm_on_scenario_1(engine: EngineEcmParams) -> (Vec<coupled::Sample>, Vec<ChainOutputs>) {
    let driveline = DrivelineParams {
        sensor: SensorParams {
            noise_std_dev_nm: 0.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let samples = coupled::run(1, engine, driveline, 0.01, 190.3).unwrap();
    let raw: Vec<RawSample> = samples
        .iter()
        .map(|s| RawSample {
            time_s: s.time_s,
            wheel_torque_left_nm: s.outputs.wheel_torque_left_nm,
            wheel_torque_right_nm: s.outputs.wheel_torque_right_nm,
            engine_speed_rad_s: s.outputs.engine_speed_rad_s,
            turbine_speed_rad_s: s.outputs.turbine_speed_rad_s,
            gearbox_output_speed_rad_s: s.outputs.gearbox_output_speed_rad_s,
            gear: s.outputs.gear,
            oil_temperature_k: s.outputs.oil_temperature_k,
            lockup_closed: s.outputs.lockup_closed,
            reference_torque_nm: s.reference_torque_nm,
        })
        .collect();
    let vehicle = |name: &str| {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/vehicle")
            .join(name);
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    };
    let tables = Tables::from_csv(
        ("gearbox_loss.csv", &vehicle("gearbox_loss.csv")),
        ("oil_pump_loss.csv", &vehicle("oil_pump_loss.csv")),
        ("converter.csv", &vehicle("converter.csv")),
        ("residual_loss.csv", &vehicle("residual_loss.csv")),
    )
    .unwrap();
    let out = run_offline(
        &ChainParameters::default(),
        &tables,
        &raw,
        FilterMode::ZeroPhase,
    )
    .unwrap();
    (samples, out)
}

/// Scenario 1 with a perfect ECM (no gain error, offset, VVT step, model lag of its own, CAN quantization or delay) and no sensor
/// noise: the offline DVM, whose tables the rig measured from the plant, follows the true
/// crankshaft torque on the plateaus within the method's own uncertainty. What is left is
/// what separates the DVM's model from the car: the rig's noise and bias, interpolation
/// between grid points, the uncalibrated residual (here: none, the demo's residual table is
/// zero). The figures are printed as measured.
#[test]
fn offline_dvm_follows_the_truth_on_the_plateaus() {
    let engine = EngineEcmParams {
        gain_error: 0.0,
        offset_nm: 0.0,
        vvt_step_nm: 0.0,
        can_delay_s: 0.0,
        model_time_constant_s: 0.0,
        can_resolution_nm: 0.0,
        ..Default::default()
    };
    let (samples, out) = dvm_on_scenario_1(engine);
    // The middle of each plateau (away from the ramps, where the 1 Hz filter smears).
    for (from, to, level) in [
        (4.0, 8.5, 250.0),
        (70.5, 73.5, 300.0),
        (135.0, 137.5, 350.0),
    ] {
        let window: Vec<_> = out
            .iter()
            .zip(&samples)
            .filter(|(_, s)| s.time_s >= from && s.time_s <= to)
            .collect();
        assert!(
            window
                .iter()
                .all(|(_, s)| (s.true_crankshaft_torque_nm - level).abs() < 0.01)
        );
        let worst = window
            .iter()
            .map(|(o, _)| o.deviation_nm.abs())
            .fold(0.0, f64::max);
        eprintln!("plateau {level} N.m: max |deviation| {worst:.3} N.m");
        // Within the ±5 % band the gearbox control needs, with room to spare.
        assert!(
            worst < 0.025 * level,
            "plateau {level}: max |deviation| {worst} N.m"
        );
    }
}
