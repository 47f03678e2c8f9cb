//! Driver scenarios: time schedules of torque request, gear request and lock-up command.
//!
//! A scenario is open loop in time: the torque request is piecewise linear between breakpoints
//! `(t, τ_req)` and held after the last one; the gear request and the lock-up command are
//! constant. A torque request ≤ 0 means fuel cut (see [`crate::engine_ecm`]). The speeds given
//! below are those the nominal demo vehicle (1700 kg, flat road, `initialVehicleSpeed` 6.7 m/s
//! ≈ 1200 rpm in 3rd) reaches; a heavier car or a grade shifts them.
//!
//! # Scenario 1: the thesis test (3rd gear, lock-up closed, warm oil)
//!
//! For each level L = 250, 300, 350 N·m in turn:
//! 1. the request ramps to L in 0.5 s and holds it while the engine sweeps ≈ 1200 → 4000 rpm
//!    (the thesis's 3→4 shift point; the gear stays in 3rd). At the start of the 300 and
//!    350 N·m sweeps the full-load curve limits the torque (264 N·m at 1200 rpm, 350 from
//!    1500 rpm): the "full-throttle-limited" plateaus;
//! 2. the request ramps to 400 N·m (full load) in 0.5 s: the engine runs on to ≈ 5500 rpm;
//! 3. the request ramps to 0 in 0.3 s (fuel cut) and the car coasts down in 3rd to ≈ 800 rpm:
//!    the coasting calibration run;
//! 4. a light request (60 N·m) brings the engine back to ≈ 1200 rpm for the next level.
//!
//! The timeline (s) is in [`SCENARIO_1_TIMELINE`]; it starts with 2 s of steady cruise at
//! 20 N·m and ends with the third coast-down at 196.3 s:
//!
//! | start \[s\] | request | what (nominal vehicle) |
//! |---|---|---|
//! | 0 | 20 N·m | cruise at 1200 rpm |
//! | 2.0 | → 250 N·m in 0.5 s | plateau, 1200 → 4000 rpm (7.5 s) |
//! | 9.5 | → 400 N·m | full load, 4000 → 5500 rpm |
//! | 12.5 | → 0 in 0.3 s | fuel-cut coast-down, 5500 → 800 rpm |
//! | 63.9 | → 60 N·m | back to 1200 rpm |
//! | 69.9 | → 300 N·m | plateau (full-load limited below 1310 rpm), 1200 → 4000 rpm (6.2 s) |
//! | 76.1 | → 400 N·m | full load, 4000 → 5500 rpm |
//! | 79.0 | → 0 | fuel-cut coast-down, 5500 → 800 rpm |
//! | 130.5 | → 60 N·m | back to 1200 rpm |
//! | 136.4 | → 350 N·m | plateau (full-load limited below 1500 rpm), 1200 → 4000 rpm (5.4 s) |
//! | 141.8 | → 400 N·m | full load, 4000 → 5500 rpm |
//! | 144.6 | → 0 | fuel-cut coast-down, 5500 → 800 rpm |
//! | 196.3 | 0 | end |
//!
//! The start times were found by running the nominal coupled plants with phase switches on
//! the engine-speed thresholds and rounding up to 0.1 s; a test checks the speeds.
//!
//! # Scenario 2: coast-down only
//!
//! Fuel cut from t = 0 (start the Driveline at `initialVehicleSpeed` ≈ 30.7 m/s for 5500 rpm
//! in 3rd); the car coasts in 3rd gear. For residual-loss calibration runs.

use crate::PlantError;

/// One phase of a scenario timeline: from `start_s`, the request goes linearly to
/// `torque_nm` over `ramp_s` and is then held until the next phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Phase {
    pub start_s: f64,
    pub ramp_s: f64,
    pub torque_nm: f64,
    /// What the phase is for (documentation and plots).
    pub label: &'static str,
}

const fn phase(start_s: f64, ramp_s: f64, torque_nm: f64, label: &'static str) -> Phase {
    Phase {
        start_s,
        ramp_s,
        torque_nm,
        label,
    }
}

/// Scenario 1 timeline (nominal demo vehicle).
pub const SCENARIO_1_TIMELINE: [Phase; 13] = [
    phase(0.0, 0.0, 20.0, "cruise at 1200 rpm"),
    phase(2.0, 0.5, 250.0, "250 N.m plateau, 1200 -> 4000 rpm"),
    phase(9.5, 0.5, 400.0, "full load, 4000 -> 5500 rpm"),
    phase(12.5, 0.3, 0.0, "fuel-cut coast-down, 5500 -> 800 rpm"),
    phase(63.9, 0.5, 60.0, "back to 1200 rpm"),
    phase(69.9, 0.5, 300.0, "300 N.m plateau, 1200 -> 4000 rpm"),
    phase(76.1, 0.5, 400.0, "full load, 4000 -> 5500 rpm"),
    phase(79.0, 0.3, 0.0, "fuel-cut coast-down, 5500 -> 800 rpm"),
    phase(130.5, 0.5, 60.0, "back to 1200 rpm"),
    phase(136.4, 0.5, 350.0, "350 N.m plateau, 1200 -> 4000 rpm"),
    phase(141.8, 0.5, 400.0, "full load, 4000 -> 5500 rpm"),
    phase(144.6, 0.3, 0.0, "fuel-cut coast-down, 5500 -> 800 rpm"),
    phase(196.3, 0.0, 0.0, "end"),
];

/// Scenario 2 timeline.
pub const SCENARIO_2_TIMELINE: [Phase; 1] = [phase(0.0, 0.0, 0.0, "fuel-cut coast-down in 3rd")];

/// Commands of the driver at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverCommands {
    /// `torqueRequest` [N·m].
    pub torque_request_nm: f64,
    /// `gearRequest`.
    pub gear_request: i32,
    /// `lockupCommand`.
    pub lockup_command: bool,
}

/// A built-in scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    timeline: &'static [Phase],
    gear: i32,
    lockup: bool,
}

impl Scenario {
    /// The built-in scenario `number` (parameter `scenario`).
    pub fn new(number: i32) -> Result<Self, PlantError> {
        match number {
            1 => Ok(Self {
                timeline: &SCENARIO_1_TIMELINE,
                gear: 3,
                lockup: true,
            }),
            2 => Ok(Self {
                timeline: &SCENARIO_2_TIMELINE,
                gear: 3,
                lockup: true,
            }),
            other => Err(PlantError::Parameter {
                name: "scenario",
                expected: "1 (thesis test) or 2 (coast-down)",
                actual: format!("{other}"),
            }),
        }
    }

    pub fn timeline(&self) -> &'static [Phase] {
        self.timeline
    }

    /// The end of the timeline \[s\] (the last phase's start plus its ramp).
    pub fn duration_s(&self) -> f64 {
        self.timeline.last().map_or(0.0, |p| p.start_s + p.ramp_s)
    }

    /// The commands at time `t_s`.
    pub fn commands(&self, t_s: f64) -> DriverCommands {
        self.commands_near(t_s, &mut 0)
    }

    /// [`Scenario::commands`], the phase search starting at `phase_hint` (the previous call's
    /// phase: communication points move forward one phase at a time) and leaving the phase
    /// found there. The result does not depend on the hint.
    ///
    /// The commands at `t` come from the last phase that has started by `t` (the first
    /// phase whose start lies after `t` ends the timeline for `t`; a NaN `t` passes every
    /// phase) and the torque of the phase before it, which a ramp starts from.
    pub fn commands_near(&self, t_s: f64, phase_hint: &mut usize) -> DriverCommands {
        let timeline = self.timeline;
        let count = timeline.len();
        // `started` = the index of the first phase that has not started by t (or `count`).
        // The starts do not decrease, so checking the neighbours of the hint is enough.
        let waits = |k: usize| t_s < timeline[k].start_s;
        let mut started = (*phase_hint).min(count);
        if !((started == 0 || !waits(started - 1)) && (started == count || waits(started))) {
            started = timeline
                .iter()
                .position(|p| t_s < p.start_s)
                .unwrap_or(count);
        }
        *phase_hint = started;
        let first = timeline.first().map_or(0.0, |p| p.torque_nm);
        let torque = match started.checked_sub(1).and_then(|k| timeline.get(k)) {
            None => first,
            Some(p) => {
                let held = started
                    .checked_sub(2)
                    .and_then(|k| timeline.get(k))
                    .map_or(first, |q| q.torque_nm);
                if p.ramp_s > 0.0 && t_s < p.start_s + p.ramp_s {
                    held + (p.torque_nm - held) * (t_s - p.start_s) / p.ramp_s
                } else {
                    p.torque_nm
                }
            }
        };
        DriverCommands {
            torque_request_nm: torque,
            gear_request: self.gear,
            lockup_command: self.lockup,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_interpolates_the_ramps() {
        let s = Scenario::new(1).unwrap();
        assert_eq!(s.commands(0.0).torque_request_nm, 20.0);
        assert_eq!(s.commands(1.99).torque_request_nm, 20.0);
        // Halfway up the first ramp: 20 + 0.5·(250 − 20) = 135.
        assert!((s.commands(2.25).torque_request_nm - 135.0).abs() < 1e-12);
        assert_eq!(s.commands(5.0).torque_request_nm, 250.0);
        assert_eq!(s.commands(20.0).torque_request_nm, 0.0);
        assert_eq!(s.commands(1e6).torque_request_nm, 0.0);
        let c = s.commands(3.0);
        assert_eq!((c.gear_request, c.lockup_command), (3, true));
    }

    /// The schedule as a scan of the whole timeline: each phase that has started replaces
    /// the torque, a ramp starting from the torque of the phase before.
    fn scanned(s: &Scenario, t_s: f64) -> f64 {
        let mut torque = s.timeline().first().map_or(0.0, |p| p.torque_nm);
        let mut held = torque;
        for p in s.timeline() {
            if t_s < p.start_s {
                break;
            }
            torque = if p.ramp_s > 0.0 && t_s < p.start_s + p.ramp_s {
                held + (p.torque_nm - held) * (t_s - p.start_s) / p.ramp_s
            } else {
                p.torque_nm
            };
            held = p.torque_nm;
        }
        torque
    }

    #[test]
    fn the_phase_hint_changes_no_command() {
        for number in [1, 2] {
            let s = Scenario::new(number).unwrap();
            let mut times: Vec<f64> = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0];
            for p in s.timeline() {
                for dt in [-1e-9, 0.0, 1e-9, 0.1] {
                    times.push(p.start_s + dt);
                    times.push(p.start_s + p.ramp_s + dt);
                }
            }
            // Forward in 10 ms steps, then the same times in a shuffled order.
            times.extend((0..20_000).map(|k| k as f64 * 0.01));
            let shuffled: Vec<f64> = (0..times.len())
                .map(|k| times[(k * 7919) % times.len()])
                .collect();
            let mut hint = 0;
            for t in times.iter().chain(&shuffled).copied() {
                let expected = scanned(&s, t);
                for start in [hint, 0, 5, 13, 99] {
                    let mut h = start;
                    let c = s.commands_near(t, &mut h);
                    assert_eq!(
                        c.torque_request_nm.to_bits(),
                        expected.to_bits(),
                        "{t} {start}"
                    );
                }
                s.commands_near(t, &mut hint);
                assert_eq!(
                    s.commands(t).torque_request_nm.to_bits(),
                    expected.to_bits()
                );
            }
        }
    }

    #[test]
    fn timelines_are_ordered() {
        for number in [1, 2] {
            let s = Scenario::new(number).unwrap();
            for pair in s.timeline().windows(2) {
                assert!(pair[0].start_s + pair[0].ramp_s <= pair[1].start_s);
            }
        }
    }

    #[test]
    fn unknown_scenario_is_refused() {
        assert!(matches!(
            Scenario::new(7),
            Err(PlantError::Parameter {
                name: "scenario",
                ..
            })
        ));
    }
}
