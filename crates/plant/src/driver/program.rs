//! The closed-loop scenarios (3–7) as programs: lists of stages, each with a demand, a gear
//! and lock-up policy, and the condition that ends it (on the inputs or on the time spent).

use super::speed_control::HOLD_BRAKE_TORQUE_NM;
use crate::vehicle_data::GEAR_RATIOS;

/// What the driver does during a stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Demand {
    /// A torque request [N·m], reached by a linear ramp over `ramp_s` from the request at the
    /// stage's start (the thesis test's phases).
    Torque { torque_nm: f64, ramp_s: f64 },
    /// A pedal position 0…1 (a step at the stage's start).
    Pedal(f64),
    /// Pedal 0 and a brake torque [N·m] at the wheels.
    Brake(f64),
    /// The speed controller on a ramp from the speed at the stage's start to `target_m_s` at
    /// `accel_m_s2`, then held.
    SpeedRamp { target_m_s: f64, accel_m_s2: f64 },
    /// The speed controller on the WLTC trace, its time counted from the stage's start.
    Wltc,
}

/// What ends a stage (besides its time limit).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Until {
    /// Only the time limit.
    Elapsed,
    /// The engine speed input at or above \[rpm\].
    EngineAboveRpm(f64),
    /// The engine speed input at or below \[rpm\].
    EngineBelowRpm(f64),
    /// The vehicle speed input at or below [m/s].
    SpeedBelowMS(f64),
    /// The engaged gear input equal to.
    GearEngaged(i32),
    /// Nothing: the last stage.
    Never,
}

/// One stage of a program.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stage {
    pub demand: Demand,
    /// `Some(g)`: gear `g` requested (schedule bypassed); `None`: the shift schedule.
    pub gear: Option<i32>,
    /// `Some(closed)`: the lock-up commanded so; `None`: the lock-up schedule.
    pub lockup: Option<bool>,
    pub until: Until,
    /// The stage ends after this long at the latest \[s\].
    pub max_s: f64,
    pub label: &'static str,
}

const fn stage(
    demand: Demand,
    gear: Option<i32>,
    lockup: Option<bool>,
    until: Until,
    max_s: f64,
    label: &'static str,
) -> Stage {
    Stage {
        demand,
        gear,
        lockup,
        until,
        max_s,
        label,
    }
}

/// Scenario 3's levels [N·m] and gears.
pub const THESIS_LEVELS_NM: [f64; 3] = [250.0, 300.0, 350.0];
pub const THESIS_GEARS: [i32; 5] = [2, 3, 4, 5, 6];
/// Scenario 3's engine-speed thresholds \[rpm\]: plateau end, coast end, recovery end.
pub const THESIS_PLATEAU_END_RPM: f64 = 4000.0;
pub const THESIS_COAST_END_RPM: f64 = 1000.0;
pub const THESIS_RECOVERY_END_RPM: f64 = 1200.0;
/// Scenario 3's light request that brings the engine back up [N·m].
pub const THESIS_RECOVERY_NM: f64 = 60.0;

/// Scenario 3: the thesis test in each of gears 2–6, lock-up closed.
fn thesis_in_gears() -> Vec<Stage> {
    use Demand::Torque;
    let locked = Some(true);
    let mut stages = vec![stage(
        Torque {
            torque_nm: 20.0,
            ramp_s: 0.0,
        },
        Some(2),
        locked,
        Until::Elapsed,
        2.0,
        "cruise at 1200 rpm in 2nd",
    )];
    for (k, &gear) in THESIS_GEARS.iter().enumerate() {
        let next = THESIS_GEARS.get(k + 1).copied();
        for (l, &level) in THESIS_LEVELS_NM.iter().enumerate() {
            let g = Some(gear);
            stages.push(stage(
                Torque {
                    torque_nm: level,
                    ramp_s: 0.5,
                },
                g,
                locked,
                Until::EngineAboveRpm(THESIS_PLATEAU_END_RPM),
                120.0,
                "plateau to 4000 rpm",
            ));
            stages.push(stage(
                Torque {
                    torque_nm: 0.0,
                    ramp_s: 0.3,
                },
                g,
                locked,
                Until::EngineBelowRpm(THESIS_COAST_END_RPM),
                240.0,
                "fuel-cut coast-down to 1000 rpm",
            ));
            let last_level = l + 1 == THESIS_LEVELS_NM.len();
            let recovery_rpm = match next {
                // Before an upshift: the speed at which the next gear turns 1200 rpm.
                Some(n) if last_level => THESIS_RECOVERY_END_RPM * ratio(gear) / ratio(n),
                None if last_level => break,
                _ => THESIS_RECOVERY_END_RPM,
            };
            stages.push(stage(
                Torque {
                    torque_nm: THESIS_RECOVERY_NM,
                    ramp_s: 0.5,
                },
                g,
                locked,
                Until::EngineAboveRpm(recovery_rpm),
                60.0,
                "light request back up",
            ));
            if let (Some(n), true) = (next, last_level) {
                stages.push(stage(
                    Torque {
                        torque_nm: 20.0,
                        ramp_s: 0.5,
                    },
                    Some(n),
                    locked,
                    Until::Elapsed,
                    2.0,
                    "upshift, then cruise at 1200 rpm",
                ));
            }
        }
    }
    stages.push(stage(
        Torque {
            torque_nm: 0.0,
            ramp_s: 0.3,
        },
        Some(6),
        locked,
        Until::Never,
        f64::INFINITY,
        "end: fuel cut",
    ));
    stages
}

fn ratio(gear: i32) -> f64 {
    usize::try_from(gear - 1)
        .ok()
        .and_then(|i| GEAR_RATIOS.get(i))
        .copied()
        .unwrap_or(1.0)
}

/// Scenario 4: the WLTC trace with the shift and lock-up schedules.
fn wltc() -> Vec<Stage> {
    vec![stage(
        Demand::Wltc,
        None,
        None,
        Until::Never,
        f64::INFINITY,
        "WLTC class 3b",
    )]
}

/// Scenario 5's launch pedals and brake torque [N·m].
pub const LAUNCH_PEDALS: [f64; 3] = [0.3, 0.6, 0.9];
pub const LAUNCH_STOP_BRAKE_NM: f64 = 1800.0;
/// How long the car is held at a stop before a launch \[s\] (enough for the schedule to
/// step down to 1st after a stop in 3rd).
pub const HOLD_AT_STOP_S: f64 = 3.0;
/// The speed below which the car counts as stopped [m/s].
pub const STOPPED_M_S: f64 = 0.05;

/// Scenario 5: launches at 30, 60, 90 % pedal up to 4th by the schedule, then a stop.
fn launches() -> Vec<Stage> {
    let hold = Demand::Brake(HOLD_BRAKE_TORQUE_NM);
    let mut stages = Vec::new();
    for pedal in LAUNCH_PEDALS {
        stages.push(stage(
            hold,
            None,
            None,
            Until::Elapsed,
            HOLD_AT_STOP_S,
            "held at a stop",
        ));
        stages.push(stage(
            Demand::Pedal(pedal),
            None,
            None,
            Until::GearEngaged(4),
            90.0,
            "launch, 1->2->3->4 by the schedule",
        ));
        stages.push(stage(
            Demand::Pedal(pedal),
            None,
            None,
            Until::Elapsed,
            1.0,
            "1 s in 4th",
        ));
        stages.push(stage(
            Demand::Brake(LAUNCH_STOP_BRAKE_NM),
            None,
            None,
            Until::SpeedBelowMS(STOPPED_M_S),
            60.0,
            "braking to a stop",
        ));
    }
    stages.push(stage(
        hold,
        None,
        None,
        Until::Never,
        f64::INFINITY,
        "end: held",
    ));
    stages
}

/// Scenario 6's pedal block: (pedal, seconds).
pub const TIP_BLOCK: [(f64, f64); 4] = [(0.1, 5.0), (0.6, 3.0), (0.1, 5.0), (0.0, 5.0)];

/// Scenario 6: tip-ins and tip-outs, two blocks in 3rd, two in 5th, lock-up closed.
fn tip_ins() -> Vec<Stage> {
    let locked = Some(true);
    let mut stages = Vec::new();
    let block = |stages: &mut Vec<Stage>, gear: i32| {
        for _ in 0..2 {
            for (pedal, seconds) in TIP_BLOCK {
                let label = if pedal > 0.5 { "tip-in" } else { "tip-out" };
                stages.push(stage(
                    Demand::Pedal(pedal),
                    Some(gear),
                    locked,
                    Until::Elapsed,
                    seconds,
                    label,
                ));
            }
        }
    };
    block(&mut stages, 3);
    stages.push(stage(
        Demand::Pedal(0.1),
        Some(4),
        locked,
        Until::Elapsed,
        1.5,
        "3 -> 4",
    ));
    stages.push(stage(
        Demand::Pedal(0.1),
        Some(5),
        locked,
        Until::Elapsed,
        2.5,
        "4 -> 5",
    ));
    block(&mut stages, 5);
    stages.push(stage(
        Demand::Pedal(0.1),
        Some(5),
        locked,
        Until::Never,
        f64::INFINITY,
        "end: 10 % in 5th",
    ));
    stages
}

/// Scenario 7's coast-downs: count, start speed [m/s], ramp [m/s²], end speed [m/s].
pub const COAST_COUNT: usize = 2;
pub const COAST_START_M_S: f64 = 100.0 / 3.6;
pub const COAST_RAMP_M_S2: f64 = 1.5;
pub const COAST_END_M_S: f64 = 10.0 / 3.6;
pub const COAST_STOP_BRAKE_NM: f64 = 1200.0;

/// Scenario 7: coast-downs with fuel cut from 100 km/h, schedules live.
fn coast_downs() -> Vec<Stage> {
    let hold = Demand::Brake(HOLD_BRAKE_TORQUE_NM);
    let mut stages = Vec::new();
    for _ in 0..COAST_COUNT {
        stages.push(stage(
            hold,
            None,
            None,
            Until::Elapsed,
            HOLD_AT_STOP_S,
            "held at a stop",
        ));
        stages.push(stage(
            Demand::SpeedRamp {
                target_m_s: COAST_START_M_S,
                accel_m_s2: COAST_RAMP_M_S2,
            },
            None,
            None,
            Until::Elapsed,
            30.0,
            "up to 100 km/h and held",
        ));
        stages.push(stage(
            Demand::Pedal(0.0),
            None,
            None,
            Until::SpeedBelowMS(COAST_END_M_S),
            240.0,
            "fuel-cut coast-down to 10 km/h",
        ));
        stages.push(stage(
            Demand::Brake(COAST_STOP_BRAKE_NM),
            None,
            None,
            Until::SpeedBelowMS(STOPPED_M_S),
            30.0,
            "braking to a stop",
        ));
    }
    stages.push(stage(
        hold,
        None,
        None,
        Until::Never,
        f64::INFINITY,
        "end: held",
    ));
    stages
}

/// The stages of closed-loop scenario `number` (3–7); empty for any other number.
pub fn stages(number: i32) -> Vec<Stage> {
    match number {
        3 => thesis_in_gears(),
        4 => wltc(),
        5 => launches(),
        6 => tip_ins(),
        7 => coast_downs(),
        _ => Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_program_ends_in_a_stage_that_never_ends() {
        for number in 3..=7 {
            let s = stages(number);
            assert!(!s.is_empty());
            for (k, st) in s.iter().enumerate() {
                let last = k + 1 == s.len();
                assert_eq!(st.until == Until::Never, last, "{number} {k}");
                assert_eq!(st.max_s.is_infinite(), last, "{number} {k}");
                assert!(st.max_s > 0.0);
            }
        }
    }

    #[test]
    fn the_thesis_program_runs_three_levels_in_each_gear() {
        let s = stages(3);
        for gear in THESIS_GEARS {
            let plateaus: Vec<f64> = s
                .iter()
                .filter(|st| st.gear == Some(gear) && st.until == Until::EngineAboveRpm(4000.0))
                .map(|st| match st.demand {
                    Demand::Torque { torque_nm, .. } => torque_nm,
                    _ => f64::NAN,
                })
                .collect();
            assert_eq!(plateaus, THESIS_LEVELS_NM, "gear {gear}");
        }
        // Before the 2 → 3 upshift the engine comes up to 1200·3.029/1.950 rpm.
        assert!(
            s.iter().any(|st| st.gear == Some(2)
                && st.until == Until::EngineAboveRpm(1200.0 * 3.029 / 1.950))
        );
        assert!(s.iter().all(|st| st.lockup == Some(true)));
    }
}
