//! The shift schedule (the TCU's strategy): upshift and downshift lines in vehicle speed ×
//! pedal, a minimum time in a gear, kick-down.
//!
//! Each line is linear in the pedal between its light-pedal value (pedal ≤ 0.2) and its
//! full-pedal value (pedal ≥ 0.9) and held outside. Vehicle speeds in km/h (the engine speed
//! in the gear the car is in, for orientation):
//!
//! | shift | up at light | up at full | | shift | down at light | down at full |
//! |---|---|---|---|---|---|---|
//! | 1→2 | 15 (2000 rpm) | 45 (6000 rpm) | | 2→1 | 8 | 33 |
//! | 2→3 | 25 (1930 rpm) | 78 (6020 rpm) | | 3→2 | 17 | 58 |
//! | 3→4 | 36 (1790 rpm) | 120 (5960 rpm) | | 4→3 | 27 | 90 |
//! | 4→5 | 46 (1710 rpm) | 160 (5940 rpm) | | 5→4 | 35 | 120 |
//! | 5→6 | 55 (1710 rpm) | 190 (5910 rpm) | | 6→5 | 44 | 144 |
//! | 6→7 | 67 (1710 rpm) | 230 | | 7→6 | 54 | 175 |
//! | 7→8 | 82 (1690 rpm) | 280 | | 8→7 | 66 | 215 |
//!
//! The full-pedal downshift lines are where the lower gear turns the engine at 4500 rpm.
//! Hysteresis: every downshift line `g+1 → g` lies below the upshift line `g → g+1` at both
//! ends, hence at every pedal.
//!
//! A line is judged with the pedal that the present wheel torque would need in the gear the
//! shift leads to: `pedal·i_g/i_target`, at most 1 (higher for an upshift, lower for a
//! downshift). A driver who holds the wheel torque after an upshift presses the pedal by
//! `i_g/i_{g+1}` further; judged this way the shift back is still on the far side of the
//! hysteresis, so the schedule does not hunt.
//!
//! - **Minimum time in a gear** [`MIN_TIME_IN_GEAR_S`] = 1 s, counted from when the engaged
//!   gear (the `gear` input) became the requested one; no new request while they differ.
//!   The lock-up (which closes 0.5 s after a shift) so stays closed for at least 0.5 s
//!   between two shifts.
//! - **Kick-down**: pedal ≥ [`KICKDOWN_PEDAL`] = 0.95 requests at once the lowest gear whose
//!   full-pedal downshift line is above the speed (several gears in one request).
//! - Otherwise one gear at a time: up when the speed is at or above the upshift line, down
//!   when it is below the downshift line.

/// Pedal at and below which the light-pedal line values hold.
pub const LIGHT_PEDAL: f64 = 0.2;
/// Pedal at and above which the full-pedal line values hold.
pub const FULL_PEDAL: f64 = 0.9;
/// Upshift `g → g+1` speeds [km/h] (light pedal, full pedal), g = 1…7.
pub const UPSHIFT_KM_H: [(f64, f64); 7] = [
    (15.0, 45.0),
    (25.0, 78.0),
    (36.0, 120.0),
    (46.0, 160.0),
    (55.0, 190.0),
    (67.0, 230.0),
    (82.0, 280.0),
];
/// Downshift `g → g−1` speeds [km/h] (light pedal, full pedal), g = 2…8.
pub const DOWNSHIFT_KM_H: [(f64, f64); 7] = [
    (8.0, 33.0),
    (17.0, 58.0),
    (27.0, 90.0),
    (35.0, 120.0),
    (44.0, 144.0),
    (54.0, 175.0),
    (66.0, 215.0),
];
/// Minimum time in a gear before the next shift request \[s\].
pub const MIN_TIME_IN_GEAR_S: f64 = 1.0;
/// Pedal at and above which kick-down acts.
pub const KICKDOWN_PEDAL: f64 = 0.95;

use super::speed_control::overall_ratio;

/// A line's speed [m/s] at `pedal`, linear between the light and the full value.
fn line_m_s((light_km_h, full_km_h): (f64, f64), pedal: f64) -> f64 {
    let share = ((pedal - LIGHT_PEDAL) / (FULL_PEDAL - LIGHT_PEDAL)).clamp(0.0, 1.0);
    (light_km_h + (full_km_h - light_km_h) * share) / 3.6
}

/// The pedal that the present wheel torque needs in gear `to` when `pedal` is needed in
/// `from`: `pedal·i_from/i_to`, at most 1.
fn judged_pedal(pedal: f64, from: i32, to: i32) -> f64 {
    (pedal * overall_ratio(from) / overall_ratio(to)).clamp(0.0, 1.0)
}

/// The upshift speed [m/s] out of `gear` (1…7) at `pedal`, judged in `gear + 1`.
pub fn upshift_speed_m_s(gear: i32, pedal: f64) -> Option<f64> {
    let index = usize::try_from(gear.checked_sub(1)?).ok()?;
    let line = *UPSHIFT_KM_H.get(index)?;
    Some(line_m_s(line, judged_pedal(pedal, gear, gear + 1)))
}

/// The downshift speed [m/s] out of `gear` (2…8) at `pedal`, judged in `gear − 1`.
pub fn downshift_speed_m_s(gear: i32, pedal: f64) -> Option<f64> {
    let index = usize::try_from(gear.checked_sub(2)?).ok()?;
    let line = *DOWNSHIFT_KM_H.get(index)?;
    Some(line_m_s(line, judged_pedal(pedal, gear, gear - 1)))
}

/// The schedule's state: the requested gear and the time it has been engaged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftSchedule {
    pub gear_request: i32,
    /// The time since the engaged gear became the requested one (0 while they differ) \[s\].
    pub in_gear_s: f64,
}

impl ShiftSchedule {
    /// A schedule that requests `gear` and may shift at once.
    pub fn new(gear: i32) -> Self {
        Self {
            gear_request: gear.clamp(1, 8),
            in_gear_s: MIN_TIME_IN_GEAR_S,
        }
    }

    /// Advances the schedule by `step_s` and returns the requested gear for the speed
    /// [m/s], the pedal and the engaged gear.
    pub fn update(
        &mut self,
        vehicle_speed_m_s: f64,
        pedal: f64,
        engaged_gear: i32,
        step_s: f64,
    ) -> i32 {
        self.track(engaged_gear, step_s);
        if self.in_gear_s < MIN_TIME_IN_GEAR_S {
            return self.gear_request;
        }
        let gear = self.gear_request;
        let mut target = gear;
        if pedal >= KICKDOWN_PEDAL {
            while let Some(down_m_s) = downshift_speed_m_s(target, 1.0) {
                if vehicle_speed_m_s >= down_m_s {
                    break;
                }
                target -= 1;
            }
        }
        if target == gear {
            if upshift_speed_m_s(gear, pedal).is_some_and(|up| vehicle_speed_m_s >= up) {
                target = gear + 1;
            } else if downshift_speed_m_s(gear, pedal).is_some_and(|down| vehicle_speed_m_s < down)
            {
                target = gear - 1;
            }
        }
        if target != gear {
            self.gear_request = target;
            self.in_gear_s = 0.0;
        }
        self.gear_request
    }

    /// Counts the time in the requested gear: 0 while the engaged gear differs from it.
    /// (A stage that bypasses the schedule sets the request and keeps this count.)
    pub fn track(&mut self, engaged_gear: i32, step_s: f64) {
        self.in_gear_s = if engaged_gear == self.gear_request {
            (self.in_gear_s + step_s.max(0.0)).min(1e9)
        } else {
            0.0
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_by_hand() {
        // 1→2 at pedal 0.1 (light): 15 km/h. At 0.3 in 1st the pedal judged in 2nd is
        // 0.3·5.25/3.029 = 0.51997, share (0.51997 − 0.2)/0.7 = 0.45710: 15 + 30·0.45710.
        assert!((upshift_speed_m_s(1, 0.1).unwrap() - 15.0 / 3.6).abs() < 1e-12);
        let judged = 0.3 * 5.25 / 3.029;
        let expected = (15.0 + 30.0 * (judged - 0.2) / 0.7) / 3.6;
        assert!((upshift_speed_m_s(1, 0.3).unwrap() - expected).abs() < 1e-12);
        // 8→7 at full pedal judged in 7th: 0.673/0.809 of the pedal.
        let judged = 1.0 * 0.673 / 0.809;
        let expected = (66.0 + 149.0 * (judged - 0.2) / 0.7) / 3.6;
        assert!((downshift_speed_m_s(8, 1.0).unwrap() - expected).abs() < 1e-12);
        assert_eq!(upshift_speed_m_s(8, 0.5), None);
        assert_eq!(downshift_speed_m_s(1, 0.5), None);
    }

    #[test]
    fn downshift_lines_lie_below_upshift_lines() {
        for gear in 1..8 {
            for k in 0..=100 {
                let pedal = f64::from(k) / 100.0;
                // The wheel torque held across the shift: the pedal scales by the ratios.
                let after = judged_pedal(pedal, gear, gear + 1);
                let up = upshift_speed_m_s(gear, pedal).unwrap();
                let down = downshift_speed_m_s(gear + 1, after).unwrap();
                assert!(down < up, "{gear} {pedal}: {down} >= {up}");
                // The pedal held across the shift.
                assert!(downshift_speed_m_s(gear + 1, pedal).unwrap() < up);
            }
        }
    }

    #[test]
    fn a_speed_held_at_a_shift_line_shifts_once() {
        for gear in 1..8 {
            let pedal = 0.4;
            let mut schedule = ShiftSchedule::new(gear);
            let line = upshift_speed_m_s(gear, pedal).unwrap();
            let mut requests = vec![gear];
            // 60 s at the line ± 0.1 km/h; the engaged gear follows the request after
            // 0.3 s; the pedal follows the wheel torque.
            let mut engaged = gear;
            let mut pending = 0.0;
            for k in 0..6000 {
                let v = line + if k % 2 == 0 { 0.03 } else { -0.03 };
                let p = judged_pedal(pedal, gear, engaged);
                let request = schedule.update(v, p, engaged, 0.01);
                if request != engaged {
                    pending += 0.01;
                    if pending >= 0.3 {
                        engaged = request;
                        pending = 0.0;
                    }
                }
                if requests.last() != Some(&request) {
                    requests.push(request);
                }
            }
            assert_eq!(requests, vec![gear, gear + 1], "gear {gear}");
        }
    }

    #[test]
    fn minimum_time_and_engaged_gear_hold_the_request() {
        let mut schedule = ShiftSchedule::new(1);
        // Fast enough for 4th at light pedal, but one gear per second (steps of 1/8 s).
        assert_eq!(schedule.update(20.0, 0.1, 1, 0.125), 2);
        for _ in 0..7 {
            assert_eq!(schedule.update(20.0, 0.1, 2, 0.125), 2);
        }
        assert_eq!(schedule.update(20.0, 0.1, 2, 0.125), 3);
        // The engaged gear lags: no new request until 3 has been engaged for 1 s.
        for _ in 0..30 {
            assert_eq!(schedule.update(20.0, 0.1, 2, 0.125), 3);
        }
        for _ in 0..7 {
            assert_eq!(schedule.update(20.0, 0.1, 3, 0.125), 3);
        }
        assert_eq!(schedule.update(20.0, 0.1, 3, 0.125), 4);
    }

    #[test]
    fn kick_down_skips_gears() {
        // 70 km/h in 6th, pedal to the floor: the full-pedal downshift lines (judged in the
        // lower gear) lie above 70 km/h down to 3rd (90 km/h line 4→3 judged at 0.75 pedal).
        let mut schedule = ShiftSchedule::new(6);
        let v = 70.0 / 3.6;
        let target = schedule.update(v, 1.0, 6, 0.1);
        let mut expected = 6;
        while downshift_speed_m_s(expected, 1.0).is_some_and(|d| v < d) {
            expected -= 1;
        }
        assert_eq!(target, expected);
        assert!(target <= 4, "{target}");
        // The same speed at pedal 0.9 (no kick-down) shifts one gear at most.
        let mut schedule = ShiftSchedule::new(6);
        assert!(schedule.update(v, 0.9, 6, 0.1) >= 5);
    }
}
