//! Stage 10: engine inertia.
//!
//! `τ_crank = τ_unc + J_e·α_e`. The ECM's modeled torque excludes the engine's own inertia
//! (engine + flexplate `J_e`), so this stage is switched by `compensateEngineInertia`.

/// Crankshaft torque [N·m] including the engine inertia term, or `τ_unc` when off.
#[inline]
pub fn crankshaft_torque(
    torque_nm: f64,
    inertia_kgm2: f64,
    engine_acceleration_rad_s2: f64,
    enabled: bool,
) -> f64 {
    if enabled {
        torque_nm + inertia_kgm2 * engine_acceleration_rad_s2
    } else {
        torque_nm
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn hand_calculation() {
        // 250 + 0.18·(−30) = 250 − 5.4 = 244.6
        assert!((super::crankshaft_torque(250.0, 0.18, -30.0, true) - 244.6).abs() < 1e-12);
        assert_eq!(super::crankshaft_torque(250.0, 0.18, -30.0, false), 250.0);
    }
}
