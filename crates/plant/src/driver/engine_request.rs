//! Pedal → torque request: `τ_req = pedal·τ_FL(ω_e)`, fuel cut on a released pedal, and the
//! idle governor that holds 750 rpm once the fuel is back on.
//!
//! | constant | value | meaning |
//! |---|---|---|
//! | [`FUEL_CUT_ENTRY_RPM`] | 1200 rpm | pedal 0 above it: fuel cut (`τ_req = 0`) |
//! | [`FUEL_CUT_REENTRY_RPM`] | 1000 rpm | in fuel cut below it: fuel back on (idle governor) |
//! | [`IDLE_SPEED_RPM`] | 750 rpm | the idle governor's set point |
//! | [`IDLE_KP_NM_PER_RPM`] | 0.2 N·m/rpm | its proportional gain |
//! | [`IDLE_KI_NM_PER_RPM_S`] | 0.5 N·m/(rpm·s) | its integral gain |
//! | [`IDLE_MAX_TORQUE_NM`] | 80 N·m | its output limit (0…80 N·m) |
//! | [`FIRED_MIN_TORQUE_NM`] | 1 N·m | the smallest request of a fired engine |
//!
//! With the fuel on, the request is `max(pedal·τ_FL(ω_e), τ_idle, 1 N·m)`: the governor's
//! output `τ_idle` is a floor that keeps the engine from stalling at a small pedal and is 0
//! well above idle (its proportional part is negative there and the integral unwinds to 0).
//! The 1 N·m floor exists because the EngineEcm reads a request ≤ 0 as fuel cut. The
//! integral stays within 0…80 N·m and does not grow while the output is at 80 N·m
//! (conditional integration, the anti-windup); it is held at 0 in fuel cut.

use crate::rad_s_to_rpm;
use crate::vehicle_data::full_load_torque_nm;

/// Pedal 0 above this engine speed cuts the fuel \[rpm\].
pub const FUEL_CUT_ENTRY_RPM: f64 = 1200.0;
/// In fuel cut, the fuel comes back on below this engine speed \[rpm\].
pub const FUEL_CUT_REENTRY_RPM: f64 = 1000.0;
/// The idle governor's set point \[rpm\].
pub const IDLE_SPEED_RPM: f64 = 750.0;
/// The idle governor's proportional gain [N·m/rpm].
pub const IDLE_KP_NM_PER_RPM: f64 = 0.2;
/// The idle governor's integral gain [N·m/(rpm·s)].
pub const IDLE_KI_NM_PER_RPM_S: f64 = 0.5;
/// The idle governor's largest request [N·m].
pub const IDLE_MAX_TORQUE_NM: f64 = 80.0;
/// The smallest request of a fired engine [N·m] (a request ≤ 0 is a fuel cut).
pub const FIRED_MIN_TORQUE_NM: f64 = 1.0;

/// The state of the pedal-to-torque map: the fuel-cut flag and the idle governor's integral.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineRequest {
    /// The fuel is cut.
    pub fuel_cut: bool,
    /// The idle governor's integral part [N·m].
    pub idle_integral_nm: f64,
}

impl EngineRequest {
    /// The torque request [N·m] for `pedal` (0…1) at engine speed `engine_speed_rad_s`,
    /// advancing the fuel-cut flag and the governor's integral over `step_s`.
    pub fn request_nm(&mut self, pedal: f64, engine_speed_rad_s: f64, step_s: f64) -> f64 {
        let speed_rpm = rad_s_to_rpm(engine_speed_rad_s);
        let pedal = pedal.clamp(0.0, 1.0);
        if pedal > 0.0 || speed_rpm < FUEL_CUT_REENTRY_RPM {
            self.fuel_cut = false;
        } else if speed_rpm > FUEL_CUT_ENTRY_RPM {
            self.fuel_cut = true;
        }
        if self.fuel_cut {
            self.idle_integral_nm = 0.0;
            return 0.0;
        }
        let idle_nm = self.idle_governor_nm(speed_rpm, step_s);
        (pedal * full_load_torque_nm(engine_speed_rad_s))
            .max(idle_nm)
            .max(FIRED_MIN_TORQUE_NM)
    }

    /// The idle governor's output [N·m] in 0…80 N·m: PI on the speed error from 750 rpm,
    /// the integral not grown while the output is at its upper limit.
    fn idle_governor_nm(&mut self, speed_rpm: f64, step_s: f64) -> f64 {
        let error_rpm = IDLE_SPEED_RPM - speed_rpm;
        let proportional_nm = IDLE_KP_NM_PER_RPM * error_rpm;
        let unclamped = proportional_nm + self.idle_integral_nm;
        let pushes_out = unclamped >= IDLE_MAX_TORQUE_NM && error_rpm > 0.0;
        if !pushes_out && step_s > 0.0 {
            self.idle_integral_nm = (self.idle_integral_nm
                + IDLE_KI_NM_PER_RPM_S * error_rpm * step_s)
                .clamp(0.0, IDLE_MAX_TORQUE_NM);
        }
        (proportional_nm + self.idle_integral_nm).clamp(0.0, IDLE_MAX_TORQUE_NM)
    }
}

/// The pedal that a torque request stands for: `τ_req / τ_FL(ω_e)`, in 0…1.
pub fn pedal_for_torque(torque_request_nm: f64, engine_speed_rad_s: f64) -> f64 {
    let full_load_nm = full_load_torque_nm(engine_speed_rad_s);
    if full_load_nm > 0.0 {
        (torque_request_nm / full_load_nm).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rpm_to_rad_s;

    #[test]
    fn pedal_scales_the_full_load_curve() {
        let mut e = EngineRequest::default();
        // 3000 rpm: 350 N·m full load; 40 % of it is 140 N·m.
        let tau = e.request_nm(0.4, rpm_to_rad_s(3000.0), 0.01);
        assert!((tau - 140.0).abs() < 1e-9, "{tau}");
        // 1250 rpm: 280 N·m; full pedal is full load.
        assert!((e.request_nm(1.0, rpm_to_rad_s(1250.0), 0.01) - 280.0).abs() < 1e-9);
        // 1200 rpm: 200 + 80·200/250 = 264 N·m, half of it 132.
        assert!((e.request_nm(0.5, rpm_to_rad_s(1200.0), 0.01) - 132.0).abs() < 1e-9);
        assert!(!e.fuel_cut);
    }

    #[test]
    fn fuel_cut_has_hysteresis() {
        let mut e = EngineRequest::default();
        // Released pedal at 1100 rpm, coming from a fired engine: fuel stays on (above 750
        // rpm the governor gives 0, so the request is the fired minimum).
        assert_eq!(e.request_nm(0.0, rpm_to_rad_s(1100.0), 0.01), 1.0);
        // Above 1200 rpm: cut.
        assert_eq!(e.request_nm(0.0, rpm_to_rad_s(1250.0), 0.01), 0.0);
        assert!(e.fuel_cut);
        // Between the thresholds the cut holds.
        assert_eq!(e.request_nm(0.0, rpm_to_rad_s(1100.0), 0.01), 0.0);
        assert_eq!(e.request_nm(0.0, rpm_to_rad_s(1001.0), 0.01), 0.0);
        // Below 1000 rpm the fuel comes back on.
        assert_eq!(e.request_nm(0.0, rpm_to_rad_s(999.0), 0.01), 1.0);
        assert!(!e.fuel_cut);
        assert_eq!(e.request_nm(0.0, rpm_to_rad_s(1150.0), 0.01), 1.0);
        // A pressed pedal ends a cut at any speed.
        e.request_nm(0.0, rpm_to_rad_s(3000.0), 0.01);
        assert!(e.fuel_cut);
        let tau = e.request_nm(0.1, rpm_to_rad_s(3000.0), 0.01);
        assert!((tau - 35.0).abs() < 1e-9);
    }

    #[test]
    fn idle_governor_is_pi_below_750_rpm_and_saturates() {
        let mut e = EngineRequest::default();
        // 650 rpm, first step of 0.1 s: P = 0.2·100 = 20, I = 0.5·100·0.1 = 5 → 25 N·m.
        let tau = e.request_nm(0.0, rpm_to_rad_s(650.0), 0.1);
        assert!((tau - 25.0).abs() < 1e-9, "{tau}");
        // Held at 650 rpm the output climbs to the 80 N·m limit; the integral stops where
        // P + I reaches it, at 80 − 20 = 60 N·m (conditional integration).
        for _ in 0..100 {
            e.request_nm(0.0, rpm_to_rad_s(650.0), 0.1);
        }
        assert!((e.request_nm(0.0, rpm_to_rad_s(650.0), 0.1) - 80.0).abs() < 1e-9);
        assert!(
            (e.idle_integral_nm - 60.0).abs() < 1e-6,
            "{}",
            e.idle_integral_nm
        );
        // Below 650 rpm the output stays at the limit.
        assert_eq!(e.request_nm(0.0, rpm_to_rad_s(500.0), 0.1), 80.0);
        // Far above idle the governor output is 0 and the integral unwinds.
        for _ in 0..1000 {
            e.request_nm(0.0, rpm_to_rad_s(990.0), 0.1);
        }
        assert_eq!(e.idle_integral_nm, 0.0);
    }

    #[test]
    fn pedal_for_torque_is_the_inverse_in_range() {
        assert!((pedal_for_torque(175.0, rpm_to_rad_s(3000.0)) - 0.5).abs() < 1e-12);
        assert_eq!(pedal_for_torque(400.0, rpm_to_rad_s(3000.0)), 1.0);
        assert_eq!(pedal_for_torque(0.0, rpm_to_rad_s(3000.0)), 0.0);
    }
}
