//! Stage 3: wheels and final drive (thesis Eq. 9, generalized).
//!
//! Driving (`τ_w ≥ 0`): `τ_o = τ_w / (i_fd·η_fd) + J_o·α_o`;
//! coasting (`τ_w < 0`): `τ_o = τ_w·η_fd / i_fd + J_o·α_o` — the Modelica `LossyGear` rule:
//! the final drive loss is always taken from the side that supplies the power, so the
//! gearbox output must deliver more than `τ_w/i_fd` when driving and, when the wheels drive
//! the engine, receives less than `|τ_w|/i_fd`.
//! `J_o` is the inertia between gearbox output and the wheel torque sensors referred to the
//! gearbox output shaft, `α_o` the gearbox output acceleration [rad/s²].

/// The gearbox output torque [N·m] from the wheel torque sum `τ_w` [N·m].
#[inline]
pub fn gearbox_output_torque(
    wheel_torque_nm: f64,
    ratio: f64,
    efficiency: f64,
    output_inertia_kgm2: f64,
    output_acceleration_rad_s2: f64,
) -> f64 {
    let through_gear = if wheel_torque_nm >= 0.0 {
        wheel_torque_nm / (ratio * efficiency)
    } else {
        wheel_torque_nm * efficiency / ratio
    };
    through_gear + output_inertia_kgm2 * output_acceleration_rad_s2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn driving_hand_calculation() {
        // 1000/(3.075·0.97) = 1000/2.98275 = 335.26108...; + 0.05·20 = 1
        let t = gearbox_output_torque(1000.0, 3.075, 0.97, 0.05, 20.0);
        assert!((t - (335.261_084_569_608_6 + 1.0)).abs() < 1e-9, "{t}");
    }

    #[test]
    fn coasting_hand_calculation() {
        // −400·0.97/3.075 = −388/3.075 = −126.17886...; + 0.05·(−10) = −0.5
        let t = gearbox_output_torque(-400.0, 3.075, 0.97, 0.05, -10.0);
        assert!((t - (-126.178_861_788_617_9 - 0.5)).abs() < 1e-9, "{t}");
    }

    #[test]
    fn thesis_case_is_sum_plus_inertia() {
        // i_fd = 1, η = 1: τ_o = τ_w + J·α = 250 + 1.6·2 = 253.2
        assert!((gearbox_output_torque(250.0, 1.0, 1.0, 1.6, 2.0) - 253.2).abs() < 1e-12);
        assert_eq!(gearbox_output_torque(0.0, 3.0, 0.9, 0.0, 0.0), 0.0);
    }
}
