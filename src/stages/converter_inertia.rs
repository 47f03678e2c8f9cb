//! Stage 8: converter inertia (thesis Eq. 12).
//!
//! `τ_conv = τ_oil + J_conv·α_e`: the converter (pump side) turns with the engine, so its
//! inertia is accelerated at the engine acceleration `α_e` [rad/s²].

/// Torque at the converter input [N·m] after its inertia.
#[inline]
pub fn converter_torque(
    oil_pump_torque_nm: f64,
    inertia_kgm2: f64,
    engine_acceleration_rad_s2: f64,
) -> f64 {
    oil_pump_torque_nm + inertia_kgm2 * engine_acceleration_rad_s2
}

#[cfg(test)]
mod tests {
    #[test]
    fn hand_calculation() {
        // 120 + 0.12·25 = 123
        assert!((super::converter_torque(120.0, 0.12, 25.0) - 123.0).abs() < 1e-12);
    }
}
