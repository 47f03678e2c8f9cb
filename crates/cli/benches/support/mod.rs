//! Shared inputs of the benchmarks: the example log of the demo vehicle (tiled to any length),
//! its chain parameters and tables, and the packaged FMUs.

#![allow(dead_code)] // each benchmark uses a part

use std::path::{Path, PathBuf};

use crankcheck::chain::{RawSample, Tables};
use crankcheck::params::ChainParameters;
use crankcheck_cli::log::read_nominated;
use crankcheck_cli::tables;
use crankcheck_cli::vehicle::{Input, Vehicle};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// The median of `v` (the mean of the middle two for an even count; NaN for none).
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    match n {
        0 => f64::NAN,
        _ if n % 2 == 1 => v[n / 2],
        _ => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// True under `cargo bench` (criterion gets `--bench`); false when `cargo test` runs the
/// benchmark once as a test, where the work is kept small.
pub fn benchmarking() -> bool {
    std::env::args().any(|a| a == "--bench")
}

/// The demo vehicle and the example log `examples/logs/thesis_3rd_gear.csv` as chain inputs,
/// repeated end to end to `n` samples on a uniform time grid at the log's step.
pub fn example_signal(n: usize) -> (ChainParameters, Tables, Vec<RawSample>) {
    let vehicle = Vehicle::load(&root().join("examples/vehicle/vehicle.toml"))
        .unwrap_or_else(|e| panic!("demo vehicle: {e}"));
    let log = read_nominated(&root().join("examples/logs/thesis_3rd_gear.csv"), &vehicle)
        .unwrap_or_else(|e| panic!("example log: {e}"));
    let (params, _) = log
        .parameters(&vehicle)
        .unwrap_or_else(|e| panic!("example log parameters: {e}"));
    let tables = tables::load(&vehicle.tables).unwrap_or_else(|e| panic!("demo tables: {e}"));
    let h = log.mean_step_s();
    let m = log.len();
    let col = |input: Input, k: usize| log.get(input)[k % m];
    let samples = (0..n)
        .map(|k| RawSample {
            time_s: k as f64 * h,
            wheel_torque_left_nm: col(Input::WheelTorqueLeft, k),
            wheel_torque_right_nm: col(Input::WheelTorqueRight, k),
            engine_speed_rad_s: col(Input::EngineSpeed, k),
            turbine_speed_rad_s: col(Input::TurbineSpeed, k),
            gearbox_output_speed_rad_s: col(Input::GearboxOutputSpeed, k),
            gear: col(Input::Gear, k) as i32,
            oil_temperature_k: col(Input::OilTemperature, k),
            lockup_closed: col(Input::LockupClosed, k) != 0.0,
            reference_torque_nm: col(Input::ReferenceTorque, k),
        })
        .collect();
    (params, tables, samples)
}

/// The folder of the packaged FMUs (`cargo xtask fmus`): `$CRANKCHECK_FMU_DIR`, else
/// `$CARGO_TARGET_DIR/fmus`, else `target/fmus`; `None` (with a message) when `name` is not
/// there.
pub fn fmu_dir(bench: &str, names: &[&str]) -> Option<PathBuf> {
    let candidates = [
        std::env::var_os("CRANKCHECK_FMU_DIR").map(PathBuf::from),
        std::env::var_os("CARGO_TARGET_DIR").map(|d| PathBuf::from(d).join("fmus")),
        Some(root().join("target/fmus")),
    ];
    for dir in candidates.into_iter().flatten() {
        if names.iter().all(|n| dir.join(format!("{n}.fmu")).is_file()) {
            return Some(dir);
        }
    }
    println!(
        "{bench}: skipped, {} not packaged (run `cargo xtask fmus`, or set CRANKCHECK_FMU_DIR)",
        names.join(", ")
    );
    None
}
