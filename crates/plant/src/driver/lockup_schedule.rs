//! The lock-up schedule: when the converter's lock-up clutch is commanded closed.
//!
//! | | condition (all of them to close, any of them to open) |
//! |---|---|
//! | close | engaged gear ≥ 3, no shift in progress (engaged gear = requested gear) for ≥ 0.5 s, vehicle speed ≥ 20 km/h, engine speed ≥ 1300 rpm |
//! | open | engaged gear < 3, a shift in progress, vehicle speed < 15 km/h (so at a launch and at a stop), or pedal 0 (coast) with engine speed < 1100 rpm |
//!
//! The gaps (20/15 km/h, 1300/1100 rpm) are the hysteresis. Closing does not look at the
//! pedal, so a pedal that hovers about 0 cannot make the lock-up chatter: once opened on
//! coast it closes again only 200 rpm higher.

use crate::rad_s_to_rpm;

/// The lowest gear the lock-up closes in.
pub const LOCKUP_MIN_GEAR: i32 = 3;
/// Closing needs at least this vehicle speed [km/h].
pub const LOCKUP_CLOSE_KM_H: f64 = 20.0;
/// Below this vehicle speed the lock-up opens [km/h].
pub const LOCKUP_OPEN_KM_H: f64 = 15.0;
/// On coast, below this engine speed the lock-up opens \[rpm\].
pub const LOCKUP_COAST_OPEN_RPM: f64 = 1100.0;
/// Closing needs at least this engine speed \[rpm\].
pub const LOCKUP_CLOSE_RPM: f64 = 1300.0;
/// Closing waits this long after a shift request ended \[s\].
pub const LOCKUP_AFTER_SHIFT_S: f64 = 0.5;

/// The lock-up schedule's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LockupSchedule {
    pub closed: bool,
    /// The time since the engaged gear last differed from the requested one \[s\].
    pub since_shift_s: f64,
}

/// What the lock-up schedule looks at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LockupSituation {
    pub vehicle_speed_m_s: f64,
    pub engine_speed_rad_s: f64,
    pub pedal: f64,
    pub gear_request: i32,
    pub engaged_gear: i32,
}

impl LockupSchedule {
    /// A schedule in the state `closed`, with no shift in the past 0.5 s counted against it.
    pub fn new(closed: bool) -> Self {
        Self {
            closed,
            since_shift_s: LOCKUP_AFTER_SHIFT_S,
        }
    }

    /// Counts the time since the last shift (a command that bypasses the schedule keeps
    /// this count, so that the schedule takes over where the command left it).
    pub fn track_shift(&mut self, shifting: bool, step_s: f64) {
        self.since_shift_s = if shifting {
            0.0
        } else {
            (self.since_shift_s + step_s.max(0.0)).min(1e9)
        };
    }

    /// Advances the schedule by `step_s`; returns the lock-up command (true = closed).
    pub fn update(&mut self, s: LockupSituation, step_s: f64) -> bool {
        let shifting = s.gear_request != s.engaged_gear;
        self.track_shift(shifting, step_s);
        let speed_km_h = s.vehicle_speed_m_s * 3.6;
        let engine_rpm = rad_s_to_rpm(s.engine_speed_rad_s);
        let coast = s.pedal <= 0.0;
        if self.closed {
            let open = shifting
                || s.engaged_gear < LOCKUP_MIN_GEAR
                || speed_km_h < LOCKUP_OPEN_KM_H
                || (coast && engine_rpm < LOCKUP_COAST_OPEN_RPM);
            self.closed = !open;
        } else {
            self.closed = !shifting
                && s.engaged_gear >= LOCKUP_MIN_GEAR
                && self.since_shift_s >= LOCKUP_AFTER_SHIFT_S
                && speed_km_h >= LOCKUP_CLOSE_KM_H
                && engine_rpm >= LOCKUP_CLOSE_RPM;
        }
        self.closed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rpm_to_rad_s;

    fn at(speed_km_h: f64, rpm: f64, pedal: f64, request: i32, engaged: i32) -> LockupSituation {
        LockupSituation {
            vehicle_speed_m_s: speed_km_h / 3.6,
            engine_speed_rad_s: rpm_to_rad_s(rpm),
            pedal,
            gear_request: request,
            engaged_gear: engaged,
        }
    }

    #[test]
    fn closes_above_20_km_h_in_third_and_opens_below_15() {
        let mut l = LockupSchedule::new(false);
        assert!(!l.update(at(19.0, 1400.0, 0.2, 3, 3), 0.1));
        assert!(!l.update(at(25.0, 1250.0, 0.2, 3, 3), 0.1));
        assert!(l.update(at(20.0, 1300.0, 0.2, 3, 3), 0.1));
        // Hysteresis: stays closed down to 15 km/h with the pedal pressed.
        assert!(l.update(at(16.0, 800.0, 0.2, 3, 3), 0.1));
        assert!(!l.update(at(14.9, 750.0, 0.2, 3, 3), 0.1));
        // Never in 2nd.
        let mut l = LockupSchedule::new(false);
        assert!(!l.update(at(60.0, 3000.0, 0.2, 2, 2), 0.1));
    }

    #[test]
    fn waits_half_a_second_after_a_shift() {
        let mut l = LockupSchedule::new(true);
        // A shift request opens it.
        assert!(!l.update(at(50.0, 2000.0, 0.3, 4, 3), 0.1));
        assert!(!l.update(at(50.0, 1500.0, 0.3, 4, 3), 0.1));
        // The shift ends; 0.5 s later (four 0.125 s steps) it closes.
        let mut closed_after = None;
        for k in 1..=10 {
            if l.update(at(50.0, 1500.0, 0.3, 4, 4), 0.125) {
                closed_after = Some(k);
                break;
            }
        }
        assert_eq!(closed_after, Some(4));
    }

    #[test]
    fn coast_opens_below_1100_rpm_and_it_recloses_only_from_1300() {
        let mut l = LockupSchedule::new(true);
        assert!(l.update(at(40.0, 1150.0, 0.0, 5, 5), 0.1));
        assert!(!l.update(at(39.0, 1090.0, 0.0, 5, 5), 0.1));
        assert!(!l.update(at(45.0, 1250.0, 0.0, 5, 5), 0.1));
        assert!(l.update(at(50.0, 1310.0, 0.0, 5, 5), 0.1));
        // Pressing the pedal again does not close it below 1300 rpm: no chatter.
        let mut l = LockupSchedule::new(true);
        assert!(!l.update(at(40.0, 1090.0, 0.0, 5, 5), 0.1));
        assert!(!l.update(at(40.0, 1090.0, 0.1, 5, 5), 0.1));
        assert!(!l.update(at(40.0, 1290.0, 0.1, 5, 5), 0.1));
        assert!(l.update(at(40.0, 1300.0, 0.1, 5, 5), 0.1));
    }
}
