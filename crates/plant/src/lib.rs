//! crankcheck-plant: forward models of the demo vehicle that produce what the car would have
//! measured, together with the *true* internal torques the DVM is meant to find.
//!
//! The models are plain Rust (no FMI, no files, no `unsafe`); the FMU crates in `fmus/` wrap
//! them. Sign convention: positive torque drives the vehicle forward, coasting torques are
//! negative; losses are positive numbers that oppose forward rotation. SI units inside.
//!
//! - [`vehicle_data`]: the demo vehicle's formulas (loss maps, converter, engine curves) and the
//!   CSV tables generated from them;
//! - [`table`]: the long-form loss-map CSV reader with multilinear interpolation;
//! - [`driver`]: the driver scenarios 1–7, the closed-loop speed driver, brake, fuel cut and
//!   idle governor, and the shift and lock-up schedules;
//! - [`engine_ecm`]: engine torque (first-order lag, full load, fuel-cut drag) and the ECM's
//!   modeled torque with its errors and CAN delay;
//! - [`driveline`]: the car's own physics: engine, converter turbine, gearbox output and
//!   vehicle bodies, open or locked converter, clutch-to-clutch shifts, losses, compliant
//!   half-shafts, oil temperature, wheel torque sensors, energy balance;
//! - [`measurement`]: torque sensor, CAN signal and toothed-wheel speed sensor as a car has them;
//! - [`noise`]: the seeded Gaussian noise source of the sensors;
//! - [`coupled`]: the three plants coupled as a co-simulation master couples their FMUs.
#![forbid(unsafe_code)]

pub mod converter;
pub mod coupled;
pub mod driveline;
pub mod driver;
pub mod engine_ecm;
pub mod losses;
pub mod math;
pub mod measurement;
pub mod noise;
pub mod oil;
pub mod rig;
pub mod table;
pub mod variation;
pub mod vehicle_data;

/// Errors of the plant models: bad parameters and bad tables.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlantError {
    /// A parameter is outside its valid range.
    #[error("parameter `{name}`: expected {expected}, got {actual}")]
    Parameter {
        name: &'static str,
        expected: &'static str,
        actual: String,
    },
    /// A table text could not be parsed.
    #[error("{source_name}, line {line}, column {column}: {message}")]
    Table {
        source_name: String,
        line: usize,
        column: usize,
        message: String,
    },
    /// A table lacks a grid point of its full grid.
    #[error("{source_name}: {message}")]
    TableGrid {
        source_name: String,
        message: String,
    },
}

/// Checks that a parameter is finite and satisfies `ok`, else a [`PlantError::Parameter`].
pub(crate) fn check(
    name: &'static str,
    value: f64,
    expected: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), PlantError> {
    if value.is_finite() && ok(value) {
        Ok(())
    } else {
        Err(PlantError::Parameter {
            name,
            expected,
            actual: format!("{value}"),
        })
    }
}

/// Converts rpm to rad/s.
pub fn rpm_to_rad_s(speed_rpm: f64) -> f64 {
    speed_rpm * std::f64::consts::PI / 30.0
}

/// Converts rad/s to rpm.
pub fn rad_s_to_rpm(speed_rad_s: f64) -> f64 {
    speed_rad_s * 30.0 / std::f64::consts::PI
}

/// Converts °C to K.
pub fn degc_to_k(temperature_degc: f64) -> f64 {
    temperature_degc + 273.15
}

/// Converts K to °C.
pub fn k_to_degc(temperature_k: f64) -> f64 {
    temperature_k - 273.15
}

/// A fixed pseudo-random sequence (xorshift64) of uniform numbers in `[lo, hi)`, for tests.
#[cfg(test)]
pub(crate) fn uniform_source(mut state: u64) -> impl FnMut(f64, f64) -> f64 {
    move |lo, hi| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        lo + (hi - lo) * (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
