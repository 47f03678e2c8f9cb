//! The built-in scenarios: numbers, durations, starting gear and lock-up, and the open-loop
//! commands of scenarios 1 and 2.

use super::timeline::{Phase, SCENARIO_1_TIMELINE, SCENARIO_2_TIMELINE, torque_at};
use crate::PlantError;

/// The valid scenario numbers, as the error message lists them.
pub const VALID_SCENARIOS: &str = "1 (thesis test in 3rd), 2 (coast-down in 3rd), \
     3 (thesis test in gears 2-6), 4 (WLTC class 3b), 5 (launches), 6 (tip-ins and tip-outs), \
     7 (coast-downs with downshifts)";

/// The commands of an open-loop scenario at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverCommands {
    /// `torqueRequest` [N·m].
    pub torque_request_nm: f64,
    /// `gearRequest`.
    pub gear_request: i32,
    /// `lockupCommand`.
    pub lockup_command: bool,
}

/// A built-in scenario (parameter `scenario`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scenario {
    number: i32,
    /// The torque timeline of an open-loop scenario; empty for a closed-loop one.
    timeline: &'static [Phase],
    initial_gear: i32,
    initial_lockup: bool,
    duration_s: f64,
}

impl Scenario {
    /// The built-in scenario `number`.
    pub fn new(number: i32) -> Result<Self, PlantError> {
        let (timeline, initial_gear, initial_lockup, duration_s): (&'static [Phase], _, _, _) =
            match number {
                1 => (&SCENARIO_1_TIMELINE, 3, true, 190.3),
                2 => (&SCENARIO_2_TIMELINE, 3, true, 60.0),
                3 => (&[], 2, true, THESIS_IN_GEARS_DURATION_S),
                4 => (&[], 1, false, 1800.0),
                5 => (&[], 1, false, LAUNCHES_DURATION_S),
                6 => (&[], 3, true, 80.0),
                7 => (&[], 1, false, COAST_DOWNS_DURATION_S),
                other => {
                    return Err(PlantError::Parameter {
                        name: "scenario",
                        expected: VALID_SCENARIOS,
                        actual: format!("{other}"),
                    });
                }
            };
        Ok(Self {
            number,
            timeline,
            initial_gear,
            initial_lockup,
            duration_s,
        })
    }

    pub fn number(&self) -> i32 {
        self.number
    }

    /// The torque timeline of an open-loop scenario (1, 2); empty for a closed-loop one.
    pub fn timeline(&self) -> &'static [Phase] {
        self.timeline
    }

    /// Scenarios 1 and 2 are functions of time only.
    pub fn is_open_loop(&self) -> bool {
        !self.timeline.is_empty()
    }

    /// The gear requested at the start.
    pub fn initial_gear(&self) -> i32 {
        self.initial_gear
    }

    /// The lock-up command at the start.
    pub fn initial_lockup(&self) -> bool {
        self.initial_lockup
    }

    /// The scenario's stated duration \[s\]: that of its timeline (scenario 1), of the trace
    /// (4), or what the nominal car needs with a margin (the closed-loop ones).
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// The open-loop commands at `t_s` (scenarios 1 and 2). A closed-loop scenario's
    /// commands depend on the car and come from a [`super::Driver`]; here they are its
    /// starting gear and lock-up with no torque.
    pub fn commands(&self, t_s: f64) -> DriverCommands {
        self.commands_near(t_s, &mut 0)
    }

    /// [`Scenario::commands`] with the phase search starting at `phase_hint`
    /// ([`torque_at`]); the result does not depend on the hint.
    pub fn commands_near(&self, t_s: f64, phase_hint: &mut usize) -> DriverCommands {
        DriverCommands {
            torque_request_nm: torque_at(self.timeline, t_s, phase_hint),
            gear_request: self.initial_gear,
            lockup_command: self.initial_lockup,
        }
    }
}

/// The stated durations of scenarios 3, 5 and 7 \[s\] (their phases end on speeds).
pub const THESIS_IN_GEARS_DURATION_S: f64 = 1300.0;
pub const LAUNCHES_DURATION_S: f64 = 90.0;
pub const COAST_DOWNS_DURATION_S: f64 = 300.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenario_1_commands_are_those_of_its_timeline() {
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
        assert_eq!(s.duration_s(), 190.3);
    }

    #[test]
    fn unknown_scenario_is_refused_with_the_valid_list() {
        for bad in [0, 8, -1, i32::MAX] {
            match Scenario::new(bad) {
                Err(PlantError::Parameter {
                    name: "scenario",
                    expected,
                    actual,
                }) => {
                    assert_eq!(actual, bad.to_string());
                    for k in 1..=7 {
                        assert!(expected.contains(&format!("{k} (")), "{expected}");
                    }
                }
                other => panic!("{other:?}"),
            }
        }
        for good in 1..=7 {
            let s = Scenario::new(good).unwrap();
            assert_eq!(s.is_open_loop(), good <= 2);
            assert!(s.duration_s() > 0.0);
        }
    }
}
