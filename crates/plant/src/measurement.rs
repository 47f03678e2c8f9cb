//! Measurement as a car makes it: the building blocks between a physical quantity of the plant
//! and the number a logger or another control unit sees.
//!
//! - [`torque_sensor`]: a wheel-hub torque sensor (bandwidth, per-revolution ripple, gain,
//!   offset, temperature drift, noise, sample-and-hold at the data acquisition's rate);
//! - [`can`]: a CAN bus signal (cycle, frame jitter, quantization, hold, transport delay), for
//!   Real signals and, without quantization, for Integer and Boolean ones;
//! - [`toothed_wheel`]: a toothed-wheel speed sensor (edge timing with a capture timer, period
//!   measurement, updated at each edge, decaying to 0 at standstill).
//!
//! # Calling convention
//!
//! The caller integrates its dynamics with sub-steps (the Driveline: `dt` ≤ 1 ms) and calls
//! `update` at the end of every sub-step with the time and the physical values at that
//! instant; between two updates a value is taken as linear in time. `value()` is what the
//! measurement shows at the time of the last update (the FMU reads it at communication
//! points). The first `update` starts the block at steady state for its values (a CAN signal
//! holds its first value, a sensor filter starts settled). Times must not decrease: an update
//! at an earlier time than the last one is an error naming the block, and changes nothing.
//! No call allocates, except a CAN signal with a 0 cycle (every update a frame), whose queue of
//! frames in flight grows to `delay/dt` entries during its first `delay` seconds.
//!
//! # Seeds
//!
//! Every block that draws random numbers owns a [`crate::noise::GaussianNoise`] stream. An FMU
//! with the seed `s` gives its measurement channel number `c` (0, 1, 2, … in the order the FMU
//! documents) the seed [`channel_seed`]`(s, c) = s XOR ((c + 1)·0xD1B5_4A32_D192_ED03)` (wrapping
//! multiplication), so each channel's draws depend only on the seed and its number, not on the
//! other channels. Two SplitMix64 streams overlap within `n` draws only if their start states
//! differ by less than `n` increments; for the XOR-derived states that chance is about
//! `n/2⁶⁴`.

pub mod can;
pub mod toothed_wheel;
pub mod torque_sensor;

use crate::PlantError;

pub use can::{CanDiscreteSignal, CanParams, CanSignal, CanState, CanValue};
pub use toothed_wheel::{ToothedWheel, ToothedWheelParams, ToothedWheelState};
pub use torque_sensor::{Ripple, TorqueSensor, TorqueSensorParams, TorqueSensorState};

/// The seed of measurement channel `channel` of an FMU seeded with `seed` (see the module
/// documentation).
pub fn channel_seed(seed: u64, channel: u32) -> u64 {
    seed ^ (u64::from(channel) + 1).wrapping_mul(0xD1B5_4A32_D192_ED03)
}

/// The tolerance within which two times are the same instant: `1e-9·max(1, |t|)` seconds
/// (accumulated step sizes `0.01 + 0.01 + …` miss `k·0.01` by far less).
pub(crate) fn time_tolerance_s(time_s: f64) -> f64 {
    1e-9 * time_s.abs().max(1.0)
}

/// Checks an update's time against the last one: finite and not earlier.
pub(crate) fn check_update_time(
    block: &'static str,
    last_s: Option<f64>,
    time_s: f64,
) -> Result<(), PlantError> {
    let ok = time_s.is_finite() && last_s.is_none_or(|last| time_s >= last);
    if ok {
        Ok(())
    } else {
        Err(PlantError::Parameter {
            name: block,
            expected: "an update time not earlier than the last one",
            actual: match last_s {
                Some(last) => format!("{time_s} s after an update at {last} s"),
                None => format!("{time_s} s"),
            },
        })
    }
}

/// The value at `time_s` of the line through `(t0, x0)` and `(t1, x1)`, `t0 ≤ time_s ≤ t1`;
/// a time within the tolerance of an end returns that end's value exactly.
pub(crate) fn interpolate(t0: f64, x0: f64, t1: f64, x1: f64, time_s: f64) -> f64 {
    let tol = time_tolerance_s(time_s);
    if (time_s - t1).abs() <= tol {
        x1
    } else if time_s <= t0 + tol {
        x0
    } else {
        x0 + (x1 - x0) * (time_s - t0) / (t1 - t0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channel_seeds_differ_by_channel_and_seed() {
        let seeds: Vec<u64> = (0..4)
            .flat_map(|s| (0..4).map(move |c| channel_seed(s, c)))
            .collect();
        for (i, a) in seeds.iter().enumerate() {
            for b in &seeds[i + 1..] {
                assert_ne!(a, b);
            }
        }
        // By hand: 1 XOR 0xD1B54A32D192ED03.
        assert_eq!(channel_seed(1, 0), 0xD1B5_4A32_D192_ED02);
    }

    #[test]
    fn an_earlier_update_is_named() {
        match check_update_time("sensor", Some(1.0), 0.5) {
            Err(PlantError::Parameter { name, actual, .. }) => {
                assert_eq!(name, "sensor");
                assert!(actual.contains("0.5"), "{actual}");
            }
            other => panic!("{other:?}"),
        }
        assert!(check_update_time("sensor", Some(1.0), 1.0).is_ok());
        assert!(check_update_time("sensor", None, f64::NAN).is_err());
    }

    #[test]
    fn interpolation_returns_ends_exactly() {
        assert_eq!(interpolate(0.0, 1.0, 0.01, 3.0, 0.01 + 1e-12), 3.0);
        assert_eq!(interpolate(0.0, 1.0, 0.01, 3.0, -1e-12), 1.0);
        assert!((interpolate(0.0, 1.0, 0.01, 3.0, 0.0025) - 1.5).abs() < 1e-12);
    }
}
