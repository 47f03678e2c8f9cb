//! Inputs every fuzz target shares: the demo vehicle and a folder of small valid tables.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use crankcheck_cli::vehicle::Vehicle;

/// The demo vehicle's `vehicle.toml`, as committed.
pub const DEMO_VEHICLE_TOML: &str = include_str!("../../../examples/vehicle/vehicle.toml");

/// The path the demo vehicle's errors name (its tables resolve against its folder).
pub fn demo_vehicle_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/vehicle/vehicle.toml")
}

/// The demo vehicle, parsed once per process and only read afterwards.
///
/// The committed file is valid (the CLI tests read it too); if it ever stops parsing, every
/// target that needs it panics with the reason, which `cargo test` then reports.
pub fn demo_vehicle() -> &'static Vehicle {
    static VEHICLE: OnceLock<Vehicle> = OnceLock::new();
    VEHICLE.get_or_init(|| {
        Vehicle::parse(DEMO_VEHICLE_TOML, &demo_vehicle_path())
            .unwrap_or_else(|e| panic!("examples/vehicle/vehicle.toml does not parse: {e}"))
    })
}

/// `loss = a + b·speed_rpm/1000 + c·|torque|`, doubled when cold, for gears 1–8: a small
/// valid loss map in the long CSV form.
fn small_loss_map(a: f64, b: f64, c: f64) -> String {
    let mut text = String::from("gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm\n");
    for gear in 1..=8 {
        for temp in [20.0, 80.0] {
            let cold = if temp < 50.0 { 2.0 } else { 1.0 };
            for speed in [600.0, 3000.0, 7000.0] {
                for torque in [-200.0_f64, 0.0, 500.0] {
                    let loss = cold * (a + b * speed / 1000.0) + c * torque.abs();
                    // Writing to a String cannot fail.
                    let _ = writeln!(text, "{gear},{temp},{speed},{torque},{loss}");
                }
            }
        }
    }
    text
}

/// A small converter factor curve (`speed_ratio,factor`).
pub const SMALL_CONVERTER: &str =
    "speed_ratio,factor\n0,0.448\n0.5,0.641\n0.8,0.909\n0.86,1\n1,1\n";
/// A small residual loss curve (`speed_rpm,residual_Nm`).
pub const SMALL_RESIDUAL: &str = "speed_rpm,residual_Nm\n800,-4\n3000,3\n3001,-2.5\n5500,-2\n";

/// A folder holding the DVM's four tables under their default names, written once per
/// process (and removed when it ends) and only read afterwards: the DVM's `resources/`.
pub fn dvm_resources() -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = tempfile::tempdir()
            .unwrap_or_else(|e| panic!("cannot create a folder for the DVM's tables: {e}"));
        let files = [
            ("gearbox_loss.csv", small_loss_map(3.0, 1.0, 0.03)),
            ("oil_pump_loss.csv", small_loss_map(1.0, 0.5, 0.002)),
            ("converter.csv", SMALL_CONVERTER.to_owned()),
            ("residual_loss.csv", SMALL_RESIDUAL.to_owned()),
        ];
        for (name, text) in files {
            let path = dir.path().join(name);
            std::fs::write(&path, text)
                .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        }
        dir
    })
    .path()
}
