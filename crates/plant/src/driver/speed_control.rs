//! The closed-loop driver: PI control of the vehicle speed on a speed trace, with
//! feed-forward of the trace's acceleration, split into pedal and brake.
//!
//! The controller's output is an acceleration demand
//! `a_dem = a_ref + K_p·e + K_i·∫e dt`, `e = v_ref − v` [m/s], turned into a wheel force
//! `F = m·a_dem` with the demo car's mass. A positive force becomes a pedal through the
//! engaged gear: `pedal = F·r / (i_g·i_fd·η) / τ_FL(ω_e)` (clamped to 0…1); a negative one a
//! brake torque `−F·r` (at most [`MAX_BRAKE_TORQUE_NM`]). Inside the dead band
//! `|a_dem| ≤ 0.05 m/s²` both are 0, so pedal and brake are never on together.
//!
//! | constant | value | meaning |
//! |---|---|---|
//! | [`SPEED_KP_PER_S`] | 1.0 1/s | proportional gain, (m/s²)/(m/s) |
//! | [`SPEED_KI_PER_S2`] | 0.25 1/s² | integral gain, (m/s²)/m: with `K_p` a double pole at −0.5 1/s |
//! | [`INTEGRAL_LIMIT_M_S2`] | 2.0 m/s² | bound of the integral part |
//! | [`DEAD_BAND_M_S2`] | 0.05 m/s² | neither pedal nor brake inside ±this demand |
//! | [`DRIVELINE_EFFICIENCY_ESTIMATE`] | 0.9 | the driver's estimate of gearbox × final drive efficiency |
//! | [`MAX_BRAKE_TORQUE_NM`] | 8000 N·m | the largest brake torque (total at the wheels) |
//! | [`HOLD_BRAKE_TORQUE_NM`] | 1500 N·m | the brake held at a stop |
//! | [`STOP_SPEED_M_S`] | 0.3 m/s | below it, with a trace at 0, the car is held by the brake |
//!
//! Anti-windup: the integral moves only while the output is not saturated in the direction
//! of the error (pedal at 1 with `e > 0`, brake at its maximum with `e < 0`), and stays
//! within ±[`INTEGRAL_LIMIT_M_S2`]. At a stop (trace 0 and `v` below [`STOP_SPEED_M_S`])
//! the brake holds the car and the integral is reset.

use crate::vehicle_data::{
    FINAL_DRIVE_RATIO, GEAR_RATIOS, TYRE_RADIUS_M, VEHICLE_MASS_KG, full_load_torque_nm,
};

/// Proportional gain [(m/s²)/(m/s)].
pub const SPEED_KP_PER_S: f64 = 1.0;
/// Integral gain [(m/s²)/m].
pub const SPEED_KI_PER_S2: f64 = 0.25;
/// Bound of the integral part [m/s²].
pub const INTEGRAL_LIMIT_M_S2: f64 = 2.0;
/// Half width of the dead band between pedal and brake [m/s²].
pub const DEAD_BAND_M_S2: f64 = 0.05;
/// The driver's estimate of the driveline efficiency.
pub const DRIVELINE_EFFICIENCY_ESTIMATE: f64 = 0.9;
/// The largest brake torque, total at the wheels [N·m].
pub const MAX_BRAKE_TORQUE_NM: f64 = 8000.0;
/// The brake torque held at a stop [N·m].
pub const HOLD_BRAKE_TORQUE_NM: f64 = 1500.0;
/// Below this speed, with the trace at 0, the car is held [m/s].
pub const STOP_SPEED_M_S: f64 = 0.3;

/// Pedal and brake: never both non-zero.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PedalBrake {
    /// 0…1.
    pub pedal: f64,
    /// Total at the wheels [N·m], ≥ 0.
    pub brake_torque_nm: f64,
}

/// The overall ratio `i_g·i_fd` of an engaged gear (gears outside 1–8 count as the nearest).
pub fn overall_ratio(gear: i32) -> f64 {
    let index = usize::try_from(gear.clamp(1, 8) - 1).unwrap_or(0);
    GEAR_RATIOS[index] * FINAL_DRIVE_RATIO
}

/// The PI speed controller's state: its integral part [m/s²].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpeedControl {
    pub integral_m_s2: f64,
}

/// What the speed controller sees at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedSituation {
    /// The trace's speed [m/s] and acceleration [m/s²] at the instant.
    pub reference_m_s: f64,
    pub reference_accel_m_s2: f64,
    /// The car's speed [m/s], engine speed [rad/s] and engaged gear.
    pub vehicle_speed_m_s: f64,
    pub engine_speed_rad_s: f64,
    pub gear: i32,
}

impl SpeedControl {
    /// Pedal and brake for the situation `s`, the integral advanced over `step_s`.
    pub fn update(&mut self, s: SpeedSituation, step_s: f64) -> PedalBrake {
        if s.reference_m_s <= 0.0 && s.vehicle_speed_m_s < STOP_SPEED_M_S {
            self.integral_m_s2 = 0.0;
            return PedalBrake {
                pedal: 0.0,
                brake_torque_nm: HOLD_BRAKE_TORQUE_NM,
            };
        }
        let error_m_s = s.reference_m_s - s.vehicle_speed_m_s;
        let demand = s.reference_accel_m_s2 + SPEED_KP_PER_S * error_m_s + self.integral_m_s2;
        let out = split(demand, s.engine_speed_rad_s, s.gear);
        let saturated_high = out.pedal >= 1.0 && error_m_s > 0.0;
        let saturated_low = out.brake_torque_nm >= MAX_BRAKE_TORQUE_NM && error_m_s < 0.0;
        if !saturated_high && !saturated_low && step_s > 0.0 {
            self.integral_m_s2 = (self.integral_m_s2 + SPEED_KI_PER_S2 * error_m_s * step_s)
                .clamp(-INTEGRAL_LIMIT_M_S2, INTEGRAL_LIMIT_M_S2);
        }
        out
    }
}

/// Splits an acceleration demand [m/s²] into pedal (through the engaged gear and the
/// full-load torque at `engine_speed_rad_s`) or brake, with the dead band between them.
pub fn split(demand_m_s2: f64, engine_speed_rad_s: f64, gear: i32) -> PedalBrake {
    let wheel_torque_nm = VEHICLE_MASS_KG * demand_m_s2 * TYRE_RADIUS_M;
    if demand_m_s2 > DEAD_BAND_M_S2 {
        let engine_torque_nm =
            wheel_torque_nm / (overall_ratio(gear) * DRIVELINE_EFFICIENCY_ESTIMATE);
        let full_load_nm = full_load_torque_nm(engine_speed_rad_s).max(1.0);
        PedalBrake {
            pedal: (engine_torque_nm / full_load_nm).clamp(0.0, 1.0),
            brake_torque_nm: 0.0,
        }
    } else if demand_m_s2 < -DEAD_BAND_M_S2 {
        PedalBrake {
            pedal: 0.0,
            brake_torque_nm: (-wheel_torque_nm).min(MAX_BRAKE_TORQUE_NM),
        }
    } else {
        PedalBrake::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rpm_to_rad_s;

    #[test]
    fn split_by_hand() {
        // 0.5 m/s² in 3rd at 3000 rpm: F = 850 N, wheel torque 272 N·m, engine torque
        // 272 / (1.95·3.075·0.9) = 50.40 N·m, pedal 50.40/350.
        let out = split(0.5, rpm_to_rad_s(3000.0), 3);
        let expected = 272.0 / (1.95 * 3.075 * 0.9) / 350.0;
        assert!((out.pedal - expected).abs() < 1e-12, "{out:?}");
        assert_eq!(out.brake_torque_nm, 0.0);
        // −1 m/s²: brake 1700·0.32 = 544 N·m.
        let out = split(-1.0, rpm_to_rad_s(3000.0), 3);
        assert!((out.brake_torque_nm - 544.0).abs() < 1e-9);
        assert_eq!(out.pedal, 0.0);
        // Dead band and limits.
        assert_eq!(split(0.04, 300.0, 3), PedalBrake::default());
        assert_eq!(split(-0.05, 300.0, 3), PedalBrake::default());
        assert_eq!(split(50.0, 300.0, 1).pedal, 1.0);
        assert_eq!(split(-50.0, 300.0, 1).brake_torque_nm, MAX_BRAKE_TORQUE_NM);
    }

    #[test]
    fn pedal_and_brake_never_overlap() {
        let mut source = crate::uniform_source(7);
        let mut control = SpeedControl::default();
        for _ in 0..100_000 {
            let s = SpeedSituation {
                reference_m_s: source(-1.0, 40.0),
                reference_accel_m_s2: source(-3.0, 3.0),
                vehicle_speed_m_s: source(0.0, 40.0),
                engine_speed_rad_s: source(0.0, 700.0),
                gear: source(0.0, 9.0) as i32,
            };
            let out = control.update(s, source(0.0, 0.1));
            assert!(out.pedal == 0.0 || out.brake_torque_nm == 0.0, "{out:?}");
            assert!((0.0..=1.0).contains(&out.pedal));
            assert!((0.0..=MAX_BRAKE_TORQUE_NM).contains(&out.brake_torque_nm));
            assert!(control.integral_m_s2.abs() <= INTEGRAL_LIMIT_M_S2);
        }
    }

    #[test]
    fn a_stop_holds_the_brake_and_resets_the_integral() {
        let mut control = SpeedControl { integral_m_s2: 1.0 };
        let s = SpeedSituation {
            reference_m_s: 0.0,
            reference_accel_m_s2: 0.0,
            vehicle_speed_m_s: 0.1,
            engine_speed_rad_s: 78.5,
            gear: 1,
        };
        let out = control.update(s, 0.1);
        assert_eq!(out.brake_torque_nm, HOLD_BRAKE_TORQUE_NM);
        assert_eq!(out.pedal, 0.0);
        assert_eq!(control.integral_m_s2, 0.0);
    }

    #[test]
    fn the_integral_does_not_wind_up_at_full_pedal() {
        let mut control = SpeedControl::default();
        let s = SpeedSituation {
            reference_m_s: 30.0,
            reference_accel_m_s2: 0.0,
            vehicle_speed_m_s: 10.0,
            engine_speed_rad_s: 300.0,
            gear: 3,
        };
        for _ in 0..1000 {
            assert_eq!(control.update(s, 0.1).pedal, 1.0);
        }
        // A 20 m/s error saturates the pedal from the first step: no integration at all.
        assert_eq!(control.integral_m_s2, 0.0);
    }
}
