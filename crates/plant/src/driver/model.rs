//! The driver as a stepped model: state, outputs from the state only, one step per
//! communication interval with the inputs sampled at its start.

use super::engine_request::{EngineRequest, pedal_for_torque};
use super::lockup_schedule::{LockupSchedule, LockupSituation};
use super::program::{Demand, Stage, Until, stages};
use super::scenario::Scenario;
use super::shift_schedule::ShiftSchedule;
use super::speed_control::{SpeedControl, SpeedSituation};
use super::timeline::torque_at;
use super::wltc::SpeedTrace;
use crate::{PlantError, rad_s_to_rpm};

/// The driver's inputs (from the Driveline).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverInputs {
    /// `vehicleSpeed` [m/s].
    pub vehicle_speed_m_s: f64,
    /// `engineSpeed` [rad/s].
    pub engine_speed_rad_s: f64,
    /// `gear`: the engaged gear.
    pub gear: i32,
}

/// The inputs' start values: standstill, 1200 rpm (125.66 rad/s), 3rd gear.
pub const START_INPUTS: DriverInputs = DriverInputs {
    vehicle_speed_m_s: 0.0,
    engine_speed_rad_s: 125.66,
    gear: 3,
};

/// The driver's outputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverOutputs {
    /// `torqueRequest` [N·m] (≤ 0: fuel cut).
    pub torque_request_nm: f64,
    /// `gearRequest`.
    pub gear_request: i32,
    /// `lockupCommand` (true = closed).
    pub lockup_command: bool,
    /// `pedal` 0…1.
    pub pedal: f64,
    /// `brakeTorque` [N·m] ≥ 0, total at the wheels.
    pub brake_torque_nm: f64,
}

/// Everything the driver remembers between steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverState {
    /// The scenario time of the outputs \[s\].
    pub time_s: f64,
    /// The program's stage and when it started \[s\].
    pub stage: usize,
    pub stage_start_s: f64,
    /// The torque request [N·m] (torque stages) or the vehicle speed [m/s] (speed ramps) at
    /// the stage's start, where its ramp starts.
    pub stage_start_value: f64,
    pub speed_control: SpeedControl,
    pub engine: EngineRequest,
    pub shift: ShiftSchedule,
    pub lockup: LockupSchedule,
    pub outputs: DriverOutputs,
}

/// The number of values in [`DriverState::to_values`].
pub const STATE_VALUES: usize = 16;

impl DriverState {
    /// The state as numbers (integers and flags as exact `f64`), for the FMU's state.
    pub fn to_values(&self) -> [f64; STATE_VALUES] {
        let o = &self.outputs;
        [
            self.time_s,
            self.stage as f64,
            self.stage_start_s,
            self.stage_start_value,
            self.speed_control.integral_m_s2,
            f64::from(u8::from(self.engine.fuel_cut)),
            self.engine.idle_integral_nm,
            f64::from(self.shift.gear_request),
            self.shift.in_gear_s,
            f64::from(u8::from(self.lockup.closed)),
            self.lockup.since_shift_s,
            o.torque_request_nm,
            f64::from(o.gear_request),
            f64::from(u8::from(o.lockup_command)),
            o.pedal,
            o.brake_torque_nm,
        ]
    }

    /// The inverse of [`DriverState::to_values`]; refuses a value that no state has.
    pub fn from_values(v: &[f64; STATE_VALUES]) -> Result<Self, PlantError> {
        let bad = |what: &'static str, expected: &'static str, value: f64| PlantError::Parameter {
            name: what,
            expected,
            actual: format!("{value}"),
        };
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return Err(bad("driver state", "finite values", *x));
        }
        let flag = |what, x: f64| match x {
            0.0 => Ok(false),
            1.0 => Ok(true),
            _ => Err(bad(what, "0 or 1", x)),
        };
        let gear = |what, x: f64| {
            if (1.0..=8.0).contains(&x) && x.fract() == 0.0 {
                Ok(x as i32)
            } else {
                Err(bad(what, "a gear 1..=8", x))
            }
        };
        if !(v[1] >= 0.0 && v[1].fract() == 0.0 && v[1] < 1e6) {
            return Err(bad("driver stage", "an index >= 0", v[1]));
        }
        Ok(Self {
            time_s: v[0],
            stage: v[1] as usize,
            stage_start_s: v[2],
            stage_start_value: v[3],
            speed_control: SpeedControl {
                integral_m_s2: v[4],
            },
            engine: EngineRequest {
                fuel_cut: flag("driver fuel cut", v[5])?,
                idle_integral_nm: v[6],
            },
            shift: ShiftSchedule {
                gear_request: gear("driver gear request", v[7])?,
                in_gear_s: v[8],
            },
            lockup: LockupSchedule {
                closed: flag("driver lock-up", v[9])?,
                since_shift_s: v[10],
            },
            outputs: DriverOutputs {
                torque_request_nm: v[11],
                gear_request: gear("gearRequest", v[12])?,
                lockup_command: flag("lockupCommand", v[13])?,
                pedal: v[14],
                brake_torque_nm: v[15],
            },
        })
    }
}

/// The driver of one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Driver {
    scenario: Scenario,
    stages: Vec<Stage>,
    trace: Option<SpeedTrace>,
    state: DriverState,
    /// Where the next timeline search starts (no result depends on it).
    phase_hint: usize,
}

fn check_inputs(inputs: DriverInputs) -> Result<(), PlantError> {
    crate::check("vehicleSpeed", inputs.vehicle_speed_m_s, "finite", |_| true)?;
    crate::check("engineSpeed", inputs.engine_speed_rad_s, "finite", |_| true)
}

impl Driver {
    /// The driver of scenario `number` at scenario time 0, its outputs computed from
    /// `inputs`.
    pub fn new(number: i32, inputs: DriverInputs) -> Result<Self, PlantError> {
        let scenario = Scenario::new(number)?;
        let stages = stages(number);
        // Where the first stage's ramp starts: at its own torque (no ramp), or at the speed.
        let start_value = match stages.first().map(|s| s.demand) {
            Some(Demand::Torque { torque_nm, .. }) => torque_nm,
            Some(Demand::SpeedRamp { .. }) => inputs.vehicle_speed_m_s,
            _ => 0.0,
        };
        let state = DriverState {
            time_s: 0.0,
            stage: 0,
            stage_start_s: 0.0,
            stage_start_value: start_value,
            speed_control: SpeedControl::default(),
            engine: EngineRequest::default(),
            shift: ShiftSchedule::new(scenario.initial_gear()),
            lockup: LockupSchedule::new(scenario.initial_lockup()),
            // Replaced by the step to time 0 below.
            outputs: DriverOutputs {
                torque_request_nm: 0.0,
                gear_request: scenario.initial_gear(),
                lockup_command: scenario.initial_lockup(),
                pedal: 0.0,
                brake_torque_nm: 0.0,
            },
        };
        let mut driver = Self::with_state(scenario, stages, state)?;
        driver.advance_to(0.0, inputs)?;
        Ok(driver)
    }

    /// The driver of scenario `number` in a saved `state`.
    pub fn from_state(number: i32, state: DriverState) -> Result<Self, PlantError> {
        Self::with_state(Scenario::new(number)?, stages(number), state)
    }

    fn with_state(
        scenario: Scenario,
        stages: Vec<Stage>,
        state: DriverState,
    ) -> Result<Self, PlantError> {
        if state.stage >= stages.len().max(1) {
            return Err(PlantError::Parameter {
                name: "driver stage",
                expected: "an index of the scenario's stages",
                actual: format!("{}", state.stage),
            });
        }
        let trace = if stages.iter().any(|s| s.demand == Demand::Wltc) {
            Some(SpeedTrace::wltc_class3()?)
        } else {
            None
        };
        Ok(Self {
            scenario,
            stages,
            trace,
            state,
            phase_hint: 0,
        })
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The outputs: functions of the state only.
    pub fn outputs(&self) -> DriverOutputs {
        self.state.outputs
    }

    pub fn state(&self) -> DriverState {
        self.state
    }

    /// The stage the program is in (`None` for an open-loop scenario).
    pub fn stage(&self) -> Option<&Stage> {
        self.stages.get(self.state.stage)
    }

    /// Steps to scenario time `time_s` (not before the present one) with the inputs
    /// sampled at the step's start; the new outputs hold from `time_s` on.
    pub fn advance_to(&mut self, time_s: f64, inputs: DriverInputs) -> Result<(), PlantError> {
        check_inputs(inputs)?;
        let step_s = time_s - self.state.time_s;
        if !time_s.is_finite() || step_s.is_nan() || step_s < 0.0 {
            return Err(PlantError::Parameter {
                name: "time",
                expected: "finite, not before the driver's time",
                actual: format!("{time_s} (driver at {})", self.state.time_s),
            });
        }
        if self.scenario.is_open_loop() {
            let torque = torque_at(self.scenario.timeline(), time_s, &mut self.phase_hint);
            self.state.outputs = DriverOutputs {
                torque_request_nm: torque,
                gear_request: self.scenario.initial_gear(),
                lockup_command: self.scenario.initial_lockup(),
                pedal: pedal_for_torque(torque, inputs.engine_speed_rad_s),
                brake_torque_nm: 0.0,
            };
        } else {
            self.next_stages(inputs);
            self.closed_loop_step(time_s, inputs, step_s);
        }
        self.state.time_s = time_s;
        Ok(())
    }

    /// Moves on past every stage whose end condition holds at the step's start.
    fn next_stages(&mut self, inputs: DriverInputs) {
        let s = &mut self.state;
        while let Some(stage) = self.stages.get(s.stage) {
            let elapsed_s = s.time_s - s.stage_start_s;
            if s.stage + 1 >= self.stages.len() || !ended(stage, inputs, elapsed_s) {
                break;
            }
            s.stage += 1;
            s.stage_start_s = s.time_s;
            s.stage_start_value = match self.stages[s.stage].demand {
                Demand::SpeedRamp { .. } => inputs.vehicle_speed_m_s,
                _ => s.outputs.torque_request_nm,
            };
        }
    }

    /// The stage's demand at `time_s` as (pedal, brake torque [N·m], torque request [N·m]
    /// of a torque stage), the speed controller advanced over `step_s`.
    fn demand_step(
        &mut self,
        stage: &Stage,
        time_s: f64,
        inputs: DriverInputs,
        step_s: f64,
    ) -> (f64, f64, Option<f64>) {
        let s = &mut self.state;
        let elapsed_s = time_s - s.stage_start_s;
        let speed = |reference_m_s, reference_accel_m_s2| SpeedSituation {
            reference_m_s,
            reference_accel_m_s2,
            vehicle_speed_m_s: inputs.vehicle_speed_m_s,
            engine_speed_rad_s: inputs.engine_speed_rad_s,
            gear: inputs.gear,
        };
        match stage.demand {
            Demand::Torque { torque_nm, ramp_s } => {
                let share = if ramp_s > 0.0 {
                    (elapsed_s / ramp_s).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let torque = s.stage_start_value + (torque_nm - s.stage_start_value) * share;
                s.engine = EngineRequest {
                    fuel_cut: torque <= 0.0,
                    idle_integral_nm: 0.0,
                };
                let pedal = pedal_for_torque(torque, inputs.engine_speed_rad_s);
                (pedal, 0.0, Some(torque))
            }
            Demand::Pedal(pedal) => (pedal.clamp(0.0, 1.0), 0.0, None),
            Demand::Brake(brake_nm) => (0.0, brake_nm, None),
            Demand::SpeedRamp {
                target_m_s,
                accel_m_s2,
            } => {
                let (v_ref, a_ref) = ramp(s.stage_start_value, target_m_s, accel_m_s2, elapsed_s);
                let out = s.speed_control.update(speed(v_ref, a_ref), step_s);
                (out.pedal, out.brake_torque_nm, None)
            }
            Demand::Wltc => {
                let (v_ref, a_ref) = self.trace.as_ref().map_or((0.0, 0.0), |t| t.at(elapsed_s));
                let out = s.speed_control.update(speed(v_ref, a_ref), step_s);
                (out.pedal, out.brake_torque_nm, None)
            }
        }
    }

    /// One step of a closed-loop scenario: the stage's demand, pedal → torque, the gear and
    /// the lock-up command.
    fn closed_loop_step(&mut self, time_s: f64, inputs: DriverInputs, step_s: f64) {
        let Some(stage) = self.stages.get(self.state.stage).copied() else {
            return;
        };
        let (pedal, brake_torque_nm, torque) = self.demand_step(&stage, time_s, inputs, step_s);
        let s = &mut self.state;
        let torque_request_nm = torque.unwrap_or_else(|| {
            s.engine
                .request_nm(pedal, inputs.engine_speed_rad_s, step_s)
        });
        let gear_request = match stage.gear {
            Some(gear) => {
                s.shift.gear_request = gear;
                s.shift.track(inputs.gear, step_s);
                gear
            }
            None => s
                .shift
                .update(inputs.vehicle_speed_m_s, pedal, inputs.gear, step_s),
        };
        let lockup_command = match stage.lockup {
            Some(closed) => {
                s.lockup.track_shift(gear_request != inputs.gear, step_s);
                s.lockup.closed = closed;
                closed
            }
            None => s.lockup.update(
                LockupSituation {
                    vehicle_speed_m_s: inputs.vehicle_speed_m_s,
                    engine_speed_rad_s: inputs.engine_speed_rad_s,
                    pedal,
                    gear_request,
                    engaged_gear: inputs.gear,
                },
                step_s,
            ),
        };
        s.outputs = DriverOutputs {
            torque_request_nm,
            gear_request,
            lockup_command,
            pedal,
            brake_torque_nm,
        };
    }
}

/// Whether `stage`'s end condition holds for `inputs` after `elapsed_s` in it.
fn ended(stage: &Stage, inputs: DriverInputs, elapsed_s: f64) -> bool {
    let rpm = rad_s_to_rpm(inputs.engine_speed_rad_s);
    elapsed_s >= stage.max_s
        || match stage.until {
            Until::Elapsed | Until::Never => false,
            Until::EngineAboveRpm(limit) => rpm >= limit,
            Until::EngineBelowRpm(limit) => rpm <= limit,
            Until::SpeedBelowMS(limit) => inputs.vehicle_speed_m_s <= limit,
            Until::GearEngaged(gear) => inputs.gear == gear,
        }
}

/// A speed ramp from `start_m_s` toward `target_m_s` at `accel_m_s2` (> 0), then held:
/// the reference speed and acceleration after `elapsed_s`.
fn ramp(start_m_s: f64, target_m_s: f64, accel_m_s2: f64, elapsed_s: f64) -> (f64, f64) {
    let reach_s = (target_m_s - start_m_s).abs() / accel_m_s2;
    let sign = if target_m_s >= start_m_s { 1.0 } else { -1.0 };
    if elapsed_s >= reach_s {
        (target_m_s, 0.0)
    } else {
        (start_m_s + sign * accel_m_s2 * elapsed_s, sign * accel_m_s2)
    }
}
