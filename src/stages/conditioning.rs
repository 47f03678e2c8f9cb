//! Stage 0: wheel torque sensor conditioning.
//!
//! Per wheel `τ_cal = g·(τ_raw − o)` (gain `g`, offset `o` in the raw signal's N·m); the sum
//! `τ_w = s_L·τ_L,cal + s_R·τ_R,cal` with the mounting signs `s_L = +1`, `s_R = −1` by
//! default (thesis Eq. 8, `T_rawwheel = T_l − T_r`: the right sensor reads inverted).
//! `τ_w` is positive when the wheels drive the vehicle.
//!
//! Auto-zero: at standstill the true wheel torque is zero, so the offset of each sensor is
//! the mean of its raw samples over a standstill window.

use std::ops::Range;

use thiserror::Error;

use crate::params::WheelSensors;

/// A standstill window that cannot be used for auto-zero.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AutoZeroError {
    #[error("auto-zero window {start}..{end} is empty or outside the {len} samples")]
    Window {
        start: usize,
        end: usize,
        len: usize,
    },
    #[error("auto-zero window holds a non-finite raw sample at index {index}")]
    NonFinite { index: usize },
}

/// `τ_cal = g·(τ_raw − o)`.
#[inline]
pub fn calibrate(raw_nm: f64, gain: f64, offset_nm: f64) -> f64 {
    gain * (raw_nm - offset_nm)
}

/// `τ_w = s_L·g_L·(τ_L − o_L) + s_R·g_R·(τ_R − o_R)`.
#[inline]
pub fn wheel_sum(sensors: &WheelSensors, raw_left_nm: f64, raw_right_nm: f64) -> f64 {
    sensors.sign_left * calibrate(raw_left_nm, sensors.gain_left, sensors.offset_left_nm)
        + sensors.sign_right * calibrate(raw_right_nm, sensors.gain_right, sensors.offset_right_nm)
}

/// The offset of one sensor: the mean of `raw[window]`.
pub fn standstill_offset(raw_nm: &[f64], window: Range<usize>) -> Result<f64, AutoZeroError> {
    if window.start >= window.end || window.end > raw_nm.len() {
        return Err(AutoZeroError::Window {
            start: window.start,
            end: window.end,
            len: raw_nm.len(),
        });
    }
    let mut sum = 0.0;
    for (i, &v) in raw_nm[window.clone()].iter().enumerate() {
        if !v.is_finite() {
            return Err(AutoZeroError::NonFinite {
                index: window.start + i,
            });
        }
        sum += v;
    }
    Ok(sum / window.len() as f64)
}

/// `sensors` with both offsets replaced by the standstill means of the raw signals.
pub fn auto_zero(
    sensors: &WheelSensors,
    raw_left_nm: &[f64],
    raw_right_nm: &[f64],
    window: Range<usize>,
) -> Result<WheelSensors, AutoZeroError> {
    Ok(WheelSensors {
        offset_left_nm: standstill_offset(raw_left_nm, window.clone())?,
        offset_right_nm: standstill_offset(raw_right_nm, window)?,
        ..*sensors
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wheel_sum_hand_calculation() {
        let s = WheelSensors {
            sign_left: 1.0,
            sign_right: -1.0,
            gain_left: 1.02,
            gain_right: 0.98,
            offset_left_nm: 5.0,
            offset_right_nm: -3.0,
        };
        // L: 1.02·(505 − 5) = 510; R: 0.98·(−497 − (−3)) = 0.98·(−494) = −484.12
        // τ_w = 510 − (−484.12) = 994.12
        assert!((wheel_sum(&s, 505.0, -497.0) - 994.12).abs() < 1e-12);
        // Default signs: T_l − T_r.
        assert_eq!(wheel_sum(&WheelSensors::default(), 400.0, -390.0), 790.0);
    }

    #[test]
    fn auto_zero_uses_window_mean() {
        let left = [2.0, 4.0, 6.0, 100.0];
        let right = [-1.0, -1.5, -2.0, -50.0];
        let s = auto_zero(&WheelSensors::default(), &left, &right, 0..3).unwrap();
        // (2 + 4 + 6)/3 = 4; (−1 − 1.5 − 2)/3 = −1.5
        assert_eq!(s.offset_left_nm, 4.0);
        assert_eq!(s.offset_right_nm, -1.5);
        assert_eq!(wheel_sum(&s, 4.0, -1.5), 0.0);
        assert!(standstill_offset(&left, 2..2).is_err());
        assert!(standstill_offset(&left, 0..5).is_err());
        assert_eq!(
            standstill_offset(&[1.0, f64::NAN], 0..2),
            Err(AutoZeroError::NonFinite { index: 1 })
        );
    }
}
