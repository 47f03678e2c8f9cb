//! Stage 6: torque converter (thesis Eq. 11).
//!
//! Speed ratio `SR = ω_t / ω_e` (turbine over pump = engine speed). `τ_eff = F(SR)·τ_in`,
//! with `F` from a 1-D table (for an open converter `F = 1/TR(SR)`, `TR` the torque ratio,
//! so `τ_eff` is the converter's pump-side torque); `F = 1` while the lock-up clutch is
//! closed (no lookup, never clamped). Signs pass through unchanged: `F > 0`.
//!
//! Guard: for `|ω_e| <` [`MIN_ENGINE_SPEED_RAD_S`] (engine stopped or stalling) the ratio
//! is undefined; `SR = 0` (stall) is used.

use crate::table::{Curve, Lookup};

/// Below this engine speed magnitude [rad/s] the speed ratio is taken as 0.
pub const MIN_ENGINE_SPEED_RAD_S: f64 = 1.0;

/// `SR = ω_t / ω_e`, 0 when `|ω_e| < MIN_ENGINE_SPEED_RAD_S`.
#[inline]
pub fn speed_ratio(turbine_speed_rad_s: f64, engine_speed_rad_s: f64) -> f64 {
    if engine_speed_rad_s.abs() < MIN_ENGINE_SPEED_RAD_S {
        0.0
    } else {
        turbine_speed_rad_s / engine_speed_rad_s
    }
}

/// `τ_eff = F(SR)·τ_in` (`F = 1` when the lock-up clutch is closed).
pub fn converter_output_torque(
    gearbox_input_torque_nm: f64,
    factor: &Curve,
    speed_ratio: f64,
    lockup_closed: bool,
) -> Lookup {
    converter_output_torque_from(
        gearbox_input_torque_nm,
        factor,
        speed_ratio,
        lockup_closed,
        &mut 0,
    )
}

/// [`converter_output_torque`] with the table search started from the cell `hint` of the
/// previous sample (updated): the same result for any hint.
#[inline]
pub fn converter_output_torque_from(
    gearbox_input_torque_nm: f64,
    factor: &Curve,
    speed_ratio: f64,
    lockup_closed: bool,
    hint: &mut usize,
) -> Lookup {
    if lockup_closed {
        return Lookup::exact(gearbox_input_torque_nm);
    }
    let f = factor.lookup_from(speed_ratio, hint);
    Lookup {
        value: f.value * gearbox_input_torque_nm,
        clamped: f.clamped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_calculation() {
        // TR: 2.23 at SR 0, 1.56 at 0.5 → F = 1/2.23, 1/1.56. At SR = 0.25:
        // F = (1/2.23 + 1/1.56)/2 = (0.448430... + 0.641025...)/2 = 0.544728...
        let f = Curve::new(vec![0.0, 0.5], vec![1.0 / 2.23, 1.0 / 1.56]).unwrap();
        let sr = speed_ratio(50.0, 200.0);
        assert_eq!(sr, 0.25);
        let l = converter_output_torque(300.0, &f, sr, false);
        let expected = 300.0 * 0.5 * (1.0 / 2.23 + 1.0 / 1.56);
        assert!((l.value - expected).abs() < 1e-12);
        assert!(!l.clamped);
        assert_eq!(
            converter_output_torque(300.0, &f, sr, true),
            Lookup::exact(300.0)
        );
        assert!(converter_output_torque(300.0, &f, 1.2, false).clamped);
        assert_eq!(speed_ratio(10.0, 0.5), 0.0);
        assert_eq!(speed_ratio(10.0, -20.0), -0.5);
    }
}
