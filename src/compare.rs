//! Comparison, gating, plateau detection and per-plateau statistics (stage 11).

use crate::params::Gate;

/// Whether a sample is evaluated (the gate of stage 11): the engaged gear is `gate.gear`, the
/// lock-up clutch is closed (when `gate.require_lockup_closed`), the oil is at least
/// `gate.min_oil_temperature_k` warm, and the last gear change lies at least
/// `gate.settle_after_shift_s` back. A non-finite temperature or time fails the gate.
pub fn is_evaluated(
    gear: i32,
    lockup_closed: bool,
    oil_temperature_k: f64,
    time_since_gear_change_s: f64,
    gate: &Gate,
) -> bool {
    gear == gate.gear
        && (lockup_closed || !gate.require_lockup_closed)
        && oil_temperature_k >= gate.min_oil_temperature_k
        && time_since_gear_change_s >= gate.settle_after_shift_s
}
