//! Small valid tables for the tests (the demo vehicle's are packaged from examples/vehicle/).

use std::fmt::Write as _;
use std::path::Path;

/// `loss = a + b·speed_rpm/1000 + c·|torque|`, larger when cold, for gears 1–8.
pub fn loss_map(a: f64, b: f64, c: f64) -> String {
    let mut text = String::from("gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm\n");
    for gear in 1..=8 {
        for temp in [20.0, 80.0] {
            let cold = if temp < 50.0 { 2.0 } else { 1.0 };
            for speed in [600.0, 3000.0, 7000.0] {
                for torque in [-200.0_f64, 0.0, 500.0] {
                    let loss = cold * (a + b * speed / 1000.0) + c * torque.abs();
                    writeln!(text, "{gear},{temp},{speed},{torque},{loss}").unwrap();
                }
            }
        }
    }
    text
}

pub const CONVERTER: &str = "speed_ratio,factor\n0,0.448\n0.5,0.641\n0.8,0.909\n0.86,1\n1,1\n";
pub const RESIDUAL: &str = "speed_rpm,residual_Nm\n800,-4\n3000,3\n3001,-2.5\n5500,-2\n";

/// Writes the four tables under their default names into `dir`.
pub fn write_tables(dir: &Path) {
    std::fs::write(dir.join("gearbox_loss.csv"), loss_map(3.0, 1.0, 0.03)).unwrap();
    std::fs::write(dir.join("oil_pump_loss.csv"), loss_map(1.0, 0.5, 0.002)).unwrap();
    std::fs::write(dir.join("converter.csv"), CONVERTER).unwrap();
    std::fs::write(dir.join("residual_loss.csv"), RESIDUAL).unwrap();
}
