//! The driver and the TCU's strategy: scenarios 1–7, a closed-loop speed driver, brake,
//! pedal → torque request (fuel cut, idle governor), shift and lock-up schedules.
//!
//! The driver is a stepped model ([`Driver`]): its outputs (`torqueRequest`, `gearRequest`,
//! `lockupCommand`, `pedal`, `brakeTorque`) are functions of its state only; the inputs
//! (`vehicleSpeed`, `engineSpeed`, `gear`, from the Driveline) sampled at the start of a step
//! act at its end. Scenarios 1 and 2 are open loop in time (a torque timeline, gear 3,
//! lock-up closed); 3–7 are programs of stages ([`program`]) that end on time, engine speed,
//! vehicle speed or the engaged gear. A torque request ≤ 0 means fuel cut (see
//! [`crate::engine_ecm`]). Speeds below are those of the nominal demo vehicle (1700 kg, flat
//! road).
//!
//! | part | module | what |
//! |---|---|---|
//! | timelines | [`timeline`] | scenarios 1 and 2: torque piecewise linear in time |
//! | speed driver | [`speed_control`] | PI + acceleration feed-forward, anti-windup, pedal/brake split with a dead band |
//! | pedal → torque | [`engine_request`] | `τ_req = pedal·τ_FL(ω_e)`, fuel cut 1200/1000 rpm, idle governor at 750 rpm |
//! | shift schedule | [`shift_schedule`] | up/down lines in speed × pedal, 1 s minimum in a gear, kick-down |
//! | lock-up schedule | [`lockup_schedule`] | closed from 3rd above 20 km/h and 1300 rpm, open on coast below 1100 rpm |
//! | WLTC | [`wltc`] | the class 3b trace, `crates/plant/data/wltc_class3.csv` |
//! | programs | [`program`] | the stages of scenarios 3–7 |
//!
//! In scenarios 1 and 2, `pedal` = `torqueRequest / τ_FL(engineSpeed)` (at most 1) and
//! `brakeTorque` = 0. In every torque stage of scenario 3 the same holds. A `gear` input
//! that differs from `gearRequest` (outside 1–8 too, such as a neutral) counts as a shift in
//! progress: no new shift request, lock-up open under the schedule.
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
//! 20 N·m and ends with the third coast-down at 190.3 s:
//!
//! | start \[s\] | request | what (nominal vehicle) |
//! |---|---|---|
//! | 0 | 20 N·m | cruise at 1200 rpm |
//! | 2.0 | → 250 N·m in 0.5 s | plateau, 1200 → 4000 rpm (7.6 s) |
//! | 9.6 | → 400 N·m | full load, 4000 → 5500 rpm |
//! | 12.6 | → 0 in 0.3 s | fuel-cut coast-down, 5500 → 800 rpm |
//! | 62.0 | → 60 N·m | back to 1200 rpm |
//! | 68.1 | → 300 N·m | plateau (full-load limited below 1310 rpm), 1200 → 4000 rpm (6.2 s) |
//! | 74.3 | → 400 N·m | full load, 4000 → 5500 rpm |
//! | 77.2 | → 0 | fuel-cut coast-down, 5500 → 800 rpm |
//! | 126.5 | → 60 N·m | back to 1200 rpm |
//! | 132.6 | → 350 N·m | plateau (full-load limited below 1500 rpm), 1200 → 4000 rpm (5.4 s) |
//! | 138.0 | → 400 N·m | full load, 4000 → 5500 rpm |
//! | 140.8 | → 0 | fuel-cut coast-down, 5500 → 800 rpm |
//! | 190.3 | 0 | end |
//!
//! The start times were found by running the nominal coupled plants with phase switches on
//! the engine-speed thresholds and rounding up to 0.1 s (`cargo run -p crankcheck-plant
//! --example scenario_1_timing`); a test checks the speeds.
//!
//! # Scenario 2: coast-down only
//!
//! Fuel cut from t = 0 (start the Driveline at `initialVehicleSpeed` ≈ 30.7 m/s for 5500 rpm
//! in 3rd); the car coasts in 3rd gear for 60 s. For residual-loss calibration runs.
//!
//! # Scenario 3: the thesis test in gears 2–6 (lock-up closed)
//!
//! For each gear 2, 3, 4, 5, 6 in turn and each level L = 250, 300, 350 N·m: the request
//! ramps to L in 0.5 s and holds until the engine speed input reaches **4000 rpm**; then to 0
//! in 0.3 s (fuel cut) until it falls to **1000 rpm**; then a light request of 60 N·m (ramp
//! 0.5 s) until **1200 rpm**, except after a gear's last level, where it runs on to
//! `1200·i_g/i_{g+1}` rpm (1864, 1606, 1432, 1465 rpm), the gear request steps up and 20 N·m
//! is held for 2 s: the next gear starts at 1200 rpm. The scenario starts with 2 s at
//! 20 N·m in 2nd (start the Driveline at 4.32 m/s ≈ 1200 rpm in 2nd) and ends after the
//! last coast-down in 6th, then holds fuel cut. Each phase also ends after a time limit
//! (plateau 120 s, coast-down 240 s, recovery 60 s) should its speed never come.
//!
//! # Scenario 4: WLTC class 3b
//!
//! The speed driver follows the WLTC class 3b trace (1800 s), the shift and lock-up
//! schedules live; start at standstill in 1st with the lock-up open.
//!
//! # Scenario 5: launches
//!
//! For pedal 30, 60 and 90 % in turn: 3 s held at a stop by the brake (1500 N·m), the pedal
//! stepped to its value until the schedule has shifted 1→2→3→4 and 4th is engaged, 1 s
//! more, then 1800 N·m of brake (pedal 0) until the car has stopped (< 0.05 m/s).
//!
//! # Scenario 6: tip-ins and tip-outs
//!
//! Gear held (schedule bypassed), lock-up closed. A block is pedal 10 % for 5 s, 60 % for
//! 3 s (tip-in), 10 % for 5 s (tip-out), 0 for 5 s (tip-out to fuel cut); two blocks in 3rd
//! (0–36 s), 3rd → 4th → 5th (36–40 s, 10 %), two blocks in 5th (40–76 s), then 10 % in 5th.
//! Start the Driveline at ≈ 8.4 m/s (1500 rpm in 3rd).
//!
//! # Scenario 7: coast-downs
//!
//! Twice: 3 s held at a stop; the speed driver on a ramp at 1.5 m/s² to 100 km/h, held
//! until 30 s after the ramp's start; pedal 0 (fuel cut) with the schedules live, so the
//! gear steps down by the downshift lines, the fuel comes back below 1000 rpm and the
//! lock-up opens on coast below 1100 rpm, until 10 km/h; then 1200 N·m of brake to a stop.
//!
//! # Durations
//!
//! | scenario | duration \[s\] |
//! |---|---|
//! | 1 | 190.3 (the timeline) |
//! | 2 | 60 |
//! | 3 | 1300 (the point-mass car: 1133) |
//! | 4 | 1800 (the trace) |
//! | 5 | 90 (68) |
//! | 6 | 80 |
//! | 7 | 300 (253) |
//!
//! The durations of 3, 5 and 7 are what the point-mass car of the tests needs (in
//! brackets: when it enters the last stage), with a margin for the inertias and losses of
//! the Driveline; a heavier car or a grade needs longer. After its last phase a scenario
//! holds its last stage (fuel cut, the brake at a stop, or 10 % pedal).

pub mod engine_request;
pub mod lockup_schedule;
mod model;
pub mod program;
mod scenario;
pub mod shift_schedule;
pub mod speed_control;
#[cfg(test)]
mod tests;
pub mod timeline;
pub mod wltc;

pub use model::{Driver, DriverInputs, DriverOutputs, DriverState, START_INPUTS, STATE_VALUES};
pub use scenario::{DriverCommands, Scenario, VALID_SCENARIOS};
pub use timeline::{Phase, SCENARIO_1_TIMELINE, SCENARIO_2_TIMELINE};
