//! Stage 9: residual ("measurement uncertainty") loss.
//!
//! `τ_unc = τ_conv + Δ(ω_e)`, `Δ` a curve over engine speed [rad/s] calibrated from a
//! coasting run as `Δ = τ_ref − τ_conv` (see [`crate::calibrate`]). `Δ` is signed: it is
//! whatever the nominal tables miss. Switched by `compensateResidualLoss`.

use crate::table::{Curve, Lookup};

/// `τ_conv + Δ(ω_e)` and the lookup's clamp flag; `τ_conv` unchanged (not clamped) when off.
pub fn uncompensated_torque(
    converter_torque_nm: f64,
    residual: &Curve,
    engine_speed_rad_s: f64,
    enabled: bool,
) -> Lookup {
    uncompensated_torque_from(
        converter_torque_nm,
        residual,
        engine_speed_rad_s,
        enabled,
        &mut 0,
    )
}

/// [`uncompensated_torque`] with the table search started from the cell `hint` of the
/// previous sample (updated): the same result for any hint.
#[inline]
pub fn uncompensated_torque_from(
    converter_torque_nm: f64,
    residual: &Curve,
    engine_speed_rad_s: f64,
    enabled: bool,
    hint: &mut usize,
) -> Lookup {
    if !enabled {
        return Lookup::exact(converter_torque_nm);
    }
    let delta = residual.lookup_from(engine_speed_rad_s, hint);
    Lookup {
        value: converter_torque_nm + delta.value,
        clamped: delta.clamped,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_calculation() {
        // Δ: −4 at 80 rad/s, +3 at 300 rad/s; at 190 rad/s: −4 + (110/220)·7 = −0.5
        let c = Curve::new(vec![80.0, 300.0], vec![-4.0, 3.0]).unwrap();
        let l = uncompensated_torque(200.0, &c, 190.0, true);
        assert!((l.value - 199.5).abs() < 1e-12);
        assert!(!l.clamped);
        let l = uncompensated_torque(200.0, &c, 50.0, true);
        assert_eq!(
            l,
            Lookup {
                value: 196.0,
                clamped: true
            }
        );
        assert_eq!(
            uncompensated_torque(200.0, &c, 50.0, false),
            Lookup::exact(200.0)
        );
    }
}
