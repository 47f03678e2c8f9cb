//! Stage 5: gearbox inertia (thesis Eq. 10).
//!
//! `τ_in ← τ_in + J_gb·α_in`: the torque at the gearbox input is the mesh torque (stage 4)
//! plus what accelerates the gearbox inertia `J_gb`, referred to its input shaft, at the
//! turbine (gearbox input) acceleration `α_in` [rad/s²]. `J_gb` may be given per gear
//! ([`crate::params::Inertias::gearbox_for_gear`]).

/// Gearbox input torque [N·m] from the mesh torque after loss compensation.
#[inline]
pub fn gearbox_input_torque(
    mesh_torque_nm: f64,
    inertia_kgm2: f64,
    input_acceleration_rad_s2: f64,
) -> f64 {
    mesh_torque_nm + inertia_kgm2 * input_acceleration_rad_s2
}

#[cfg(test)]
mod tests {
    #[test]
    fn hand_calculation() {
        // 180 + 0.035·(−40) = 180 − 1.4 = 178.6
        assert!((super::gearbox_input_torque(180.0, 0.035, -40.0) - 178.6).abs() < 1e-12);
    }
}
