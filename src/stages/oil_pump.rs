//! Stage 7: oil pump loss.
//!
//! `τ_oil = τ_eff + L_p(ω_e, τ_oil, gear, θ_oil)`: the pump sits on the converter's impeller
//! (engine) side and its loss table is indexed by the converter *input* torque, which is
//! the unknown; it is inverted by the same fixed-point scheme as stage 4
//! ([`super::gearbox_loss::invert_loss`]) with `b = τ_eff`. The loss is a positive torque the
//! engine supplies, when driving and when coasting.

use crate::params::LossIteration;
use crate::stages::gearbox_loss::{Inversion, invert_loss};
use crate::table::{CellHints, LossMap, UnknownGear};

/// `τ_oil` from `τ_eff` with the pump loss map of `gear` at engine speed and oil temperature.
pub fn oil_pump_torque(
    converter_output_torque_nm: f64,
    map: &LossMap,
    gear: i32,
    oil_temperature_k: f64,
    engine_speed_rad_s: f64,
    settings: &LossIteration,
) -> Result<Inversion, UnknownGear> {
    oil_pump_torque_from(
        converter_output_torque_nm,
        map,
        gear,
        oil_temperature_k,
        engine_speed_rad_s,
        settings,
        &mut CellHints::default(),
    )
}

/// [`oil_pump_torque`] with the table searches started from the cells of the previous
/// sample (`hints`, updated): the same result for any hints.
#[inline(always)]
pub fn oil_pump_torque_from(
    converter_output_torque_nm: f64,
    map: &LossMap,
    gear: i32,
    oil_temperature_k: f64,
    engine_speed_rad_s: f64,
    settings: &LossIteration,
    hints: &mut CellHints,
) -> Result<Inversion, UnknownGear> {
    // Temperature and speed are fixed during the inversion: locate them once; the torque
    // cell is searched from the previous one and its two break-point values kept.
    let mut slice =
        map.table_from(gear, hints.gear_mut())?
            .slice(oil_temperature_k, engine_speed_rad_s, hints);
    let result = invert_loss(converter_output_torque_nm, settings, |t| slice.lookup(t));
    *hints = hints.with_cells_of(&slice);
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::table::Axis;

    #[test]
    fn hand_calculation() {
        // L_p = 1 + 0.01·ω + 0.005·τ (linear, so the grid reproduces it exactly).
        // ω = 200, τ_eff = 100: τ = 100 + 3 + 0.005·τ → τ = 103/0.995 = 103.517588...
        let ax = |p: Vec<f64>| Axis::new(p).unwrap();
        let map = LossMap::from_fn(
            &[3],
            ax(vec![353.15]),
            ax(vec![0.0, 600.0]),
            ax(vec![-500.0, 500.0]),
            |_, _, w, t| 1.0 + 0.01 * w + 0.005 * t,
        )
        .unwrap();
        let s = LossIteration {
            max_iterations: 50,
            tolerance_nm: 1e-12,
        };
        let r = oil_pump_torque(100.0, &map, 3, 353.15, 200.0, &s).unwrap();
        assert!((r.torque_nm - 103.0 / 0.995).abs() < 1e-9, "{r:?}");
        assert!(oil_pump_torque(100.0, &map, 2, 353.15, 200.0, &s).is_err());
    }
}
