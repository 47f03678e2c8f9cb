//! Driveline, vehicle and wheel torque sensors: the car's own physics, with an open or closed
//! torque converter and clutch-to-clutch shifts through gears 1–8.
//!
//! It shares nothing with the DVM: no code, no tables, no equations.
//!
//! Four bodies (engine + converter pump, turbine + gearbox input, gearbox output + final
//! drive, wheels + vehicle) joined by the converter and its lock-up clutch, the gearbox's
//! clutch paths and the compliant half-shafts; the equations and the torques between the
//! bodies are in [`bodies`], the shift sequence and the engine torque intervention in
//! [`shift`]. The losses are the physics laws of [`crate::losses`], [`crate::converter`] (not
//! the DVM's tables: those are measured from these laws by the simulated rig of
//! [`crate::rig`]). The oil temperature follows `C·dθ/dt = P_loss − G·(θ − θ_amb)`, `P_loss`
//! every loss inside the transmission.
//!
//! # Clutches: slipping or locked
//!
//! The lock-up clutch and each gear's clutch path are either *slipping* (they carry their
//! capacity against the slip) or *locked* (their two sides turn together and they carry the
//! torque that keeps them so). The mode is fixed over an RK4 sub-step and changes between
//! sub-steps: a locked clutch whose torque exceeds its capacity breaks loose (slipping in the
//! direction of that torque); a slipping clutch whose slip changes sign within a sub-step
//! locks, and the bodies' speeds are made equal by the impulse that conserves their angular
//! momentum (referred through the ratio). The kinetic energy that impulse removes (a fraction
//! of a joule: the slip is what one sub-step left) is booked as that clutch's loss, so the
//! energy balance stays exact.
//!
//! The lock-up clutch's capacity ramps to `lockup.capacity` over `lockup.engageTime` when
//! `lockupCommand` is true (the slip falls as the capacity passes the converter torque, and
//! the clutch locks at zero slip) and back to 0 over `lockup.releaseTime` when it is false. A
//! change of `gearRequest` starts a shift (see [`shift`]); requests outside 1..=8 are kept
//! out and reported by [`Driveline::ignored_commands`].
//!
//! # Energy
//!
//! Every power (engine, accessory, road, brake and each loss) is integrated with the states, so
//! `W_engine − Σ W_losses − W_road − W_brake − ΔE_stored` is zero to the integrator's accuracy
//! ([`Driveline::energy`], [`Driveline::stored_energy_j`]).
//!
//! # Sensors
//!
//! Each hub sensor carries half the shaft torque; the right one is mounted inverted (it sees
//! `−τ_s/2`). Each is a [`crate::measurement::TorqueSensor`] updated at every sub-step end:
//! `sensor.bandwidth` (first order), the once- and twice-per-revolution ripple of the wheel
//! angle (`sensor.rippleAmplitude`), gain (`sensor.gain*`), offset (`sensor.offset*`) and its
//! drift with the ambient temperature (`sensor.offsetDrift`), noise (`sensor.noiseStdDev`)
//! drawn once per sample of the data acquisition (`sensor.sampleRate`, sample and hold), the
//! left sensor seeded as measurement channel 0 of `seed`, the right one as channel 1. With
//! bandwidth, ripple, drift and noise 0 the signals are `gain_L·τ_s/2 + offset_L` and
//! `−gain_R·τ_s/2 + offset_R`. Nothing of the measurement feeds back into the physics.
//!
//! # Integration
//!
//! Classic fixed-step RK4, `n = ⌈h/h_max⌉` equal sub-steps per communication step `h`, the
//! inputs and the clutch capacities held over a sub-step; `h_max = min(solver.maxStepSize,
//! 0.5/ω)`, `ω` the half-shaft mode's fastest rate ([`DrivelineParams::stable_sub_step_s`]).

pub mod bodies;
pub mod bus;
pub mod params;
pub mod shift;
pub mod snapshot;

pub use params::{DrivelineParams, LockupParams, SensorParams, ShiftParams};

use crate::PlantError;
use crate::check;
use crate::measurement::{TorqueSensor, channel_seed};
use bodies::{Drive, Energy, Internals, Mode, Model, Path, StateVector, ix};
use shift::{Phase, ShiftControl};

/// Inputs, held over a communication step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivelineInputs {
    /// `trueCrankshaftTorque` [N·m].
    pub true_crankshaft_torque_nm: f64,
    /// `gearRequest`.
    pub gear_request: i32,
    /// `lockupCommand`.
    pub lockup_command: bool,
    /// `brakeTorque` [N·m], ≥ 0, total at the wheels.
    pub brake_torque_nm: f64,
}

/// Everything the Driveline FMU reports at a communication point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrivelineOutputs {
    pub wheel_torque_left_nm: f64,
    pub wheel_torque_right_nm: f64,
    pub engine_speed_rad_s: f64,
    pub turbine_speed_rad_s: f64,
    pub gearbox_output_speed_rad_s: f64,
    /// The engaged gear (during a shift, the off-going one until the on-coming one locks).
    pub gear: i32,
    pub oil_temperature_k: f64,
    /// The lock-up clutch is locked (no slip).
    pub lockup_closed: bool,
    pub vehicle_speed_m_s: f64,
    /// `shiftPhase` (see [`shift::Phase::number`]).
    pub shift_phase: i32,
    /// `torqueIntervention` [N·m]: the reduction the gearbox control asks of the engine.
    pub torque_intervention_nm: f64,
    /// `trueOilPumpInputTorque`: `τ_c − τ_acc − J_E·α_e` [N·m].
    pub oil_pump_input_torque_nm: f64,
    /// `trueGearboxLoss`: drag plus the mesh losses of the applied paths, input-referred [N·m].
    pub gearbox_loss_nm: f64,
    /// The `can…` outputs: the signals as a bus logger records them.
    pub bus: bus::BusValues,
    pub internals: Internals,
}

/// Commands that were not followed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IgnoredCommands {
    /// A `gearRequest` outside 1..=8.
    pub gear_out_of_range: bool,
}

/// The driveline plant.
#[derive(Debug, Clone, PartialEq)]
pub struct Driveline {
    params: DrivelineParams,
    model: Model,
    x: StateVector,
    time_s: f64,
    /// Locked clutches: the lock-up clutch, and the gear index of the locked path.
    lockup_locked: bool,
    locked_gear: Option<usize>,
    lockup_capacity_nm: f64,
    lockup_slip_sign: f64,
    /// Held slip sign of each gear's path.
    path_slip_signs: [f64; 8],
    shift: ShiftControl,
    intervention_nm: f64,
    line_pressure_pa: f64,
    last: Internals,
    inputs: DrivelineInputs,
    /// The hub torque sensors (measurement channels 0 and 1 of `seed`).
    sensors: [TorqueSensor; 2],
    /// The signals on the bus (channels 2–7).
    bus: bus::Bus,
    ignored: IgnoredCommands,
    sub_step_limit_s: f64,
}

/// A gear request as an index 0..8, if it is one.
fn gear_index(gear: i32) -> Option<usize> {
    usize::try_from(gear)
        .ok()?
        .checked_sub(1)
        .filter(|&i| i < 8)
}

fn sign(value: f64) -> f64 {
    if value < 0.0 { -1.0 } else { 1.0 }
}

impl Driveline {
    /// Builds the plant at `start_time_s`: the gear and lock-up state come from `inputs`, the
    /// vehicle speed from `initialVehicleSpeed`; with the lock-up clutch open the engine speed
    /// is where the converter takes the engine's torque; the half-shaft twist is set so both
    /// sides accelerate alike (no start-up shuffle).
    pub fn new(
        params: DrivelineParams,
        start_time_s: f64,
        inputs: DrivelineInputs,
    ) -> Result<Self, PlantError> {
        params.validate()?;
        check_inputs(&inputs)?;
        let gear = gear_index(inputs.gear_request).ok_or(PlantError::Parameter {
            name: "gearRequest",
            expected: "a forward gear 1..=8 at initialization",
            actual: format!("{}", inputs.gear_request),
        })?;
        let model = Model {
            bodies: params.bodies(),
            road: params.road_load(),
            losses: params.losses(),
        };
        let ratio = params.gear_ratios[gear];
        let wheel = params.initial_vehicle_speed_m_s / params.tyre_radius_m;
        let turbine = wheel * params.final_drive_ratio * ratio;
        let mut x = [0.0; ix::LEN];
        x[ix::ENGINE_SPEED] = turbine;
        x[ix::TURBINE_SPEED] = turbine;
        x[ix::OUTPUT_SPEED] = wheel * params.final_drive_ratio;
        x[ix::WHEEL_SPEED] = wheel;
        x[ix::OIL_TEMPERATURE] = params.initial_oil_temperature_k;
        let mut plant = Self {
            sub_step_limit_s: params.max_sub_step_s.min(params.stable_sub_step_s()),
            lockup_capacity_nm: if inputs.lockup_command {
                params.lockup.capacity_nm
            } else {
                0.0
            },
            line_pressure_pa: params
                .oil_pump
                .line_pressure_pa(inputs.true_crankshaft_torque_nm),
            sensors: hub_sensors(&params)?,
            bus: bus::Bus::new(params.bus, params.sensor.seed, start_time_s, &x)?,
            params,
            model,
            x,
            time_s: start_time_s,
            lockup_locked: inputs.lockup_command,
            locked_gear: Some(gear),
            lockup_slip_sign: 1.0,
            path_slip_signs: [1.0; 8],
            shift: ShiftControl::new(gear),
            intervention_nm: 0.0,
            last: Internals::default(),
            inputs,
            ignored: IgnoredCommands::default(),
        };
        if !inputs.lockup_command {
            plant.x[ix::ENGINE_SPEED] = plant.converter_equilibrium();
        }
        plant.x[ix::TWIST] = plant.balanced_twist();
        plant.last = plant.evaluate().1;
        plant.bus = bus::Bus::new(
            plant.params.bus,
            plant.params.sensor.seed,
            start_time_s,
            &plant.x,
        )?;
        plant.update_sensors()?;
        Ok(plant)
    }

    pub fn params(&self) -> &DrivelineParams {
        &self.params
    }
    pub fn time_s(&self) -> f64 {
        self.time_s
    }
    /// The engaged gear 1..=8.
    pub fn gear(&self) -> i32 {
        // The index is below 8.
        self.shift.engaged as i32 + 1
    }
    pub fn ignored_commands(&self) -> IgnoredCommands {
        self.ignored
    }
    /// The state vector (speeds, twist, oil temperature, angles, energies).
    pub fn state(&self) -> &StateVector {
        &self.x
    }
    /// The energies integrated since the start.
    pub fn energy(&self) -> Energy {
        Energy::from_state(&self.x)
    }
    /// Kinetic and elastic energy stored now [J].
    pub fn stored_energy_j(&self) -> f64 {
        self.model.stored_energy_j(&self.x)
    }
    pub fn shift_phase(&self) -> Phase {
        self.shift.phase
    }

    /// The mode and held inputs of the next sub-step, with the clutch capacities of `command`.
    fn drive(&self, paths: [Option<Path>; 2]) -> (Mode, Drive) {
        let locked_path = self.locked_gear.and_then(|g| {
            paths
                .iter()
                .position(|p| p.is_some_and(|p| p.gear_index == g))
        });
        let mut paths = paths;
        for path in paths.iter_mut().flatten() {
            path.slip_sign = self.path_slip_signs[path.gear_index];
        }
        let drive = Drive {
            crankshaft_torque_nm: self.inputs.true_crankshaft_torque_nm,
            accessory_torque_nm: self.params.accessory_torque_nm,
            brake_torque_nm: self.inputs.brake_torque_nm,
            lockup_capacity_nm: self.lockup_capacity_nm,
            lockup_slip_sign: self.lockup_slip_sign,
            paths,
            spin_gear_index: self.shift.engaged,
            line_pressure_pa: self.line_pressure_pa,
        };
        (
            Mode {
                lockup_locked: self.lockup_locked,
                locked_path,
            },
            drive,
        )
    }

    /// The capacities the controls apply now (without advancing them).
    fn current_paths(&self) -> [Option<Path>; 2] {
        let mut shift = self.shift;
        self.command(&mut shift).0
    }

    fn command(&self, shift: &mut ShiftControl) -> ([Option<Path>; 2], f64) {
        let b = &self.model.bodies;
        let sync_inertia = if self.lockup_locked {
            b.engine_kgm2 + b.turbine_kgm2
        } else {
            b.turbine_kgm2
        };
        let w_o = self.x[ix::OUTPUT_SPEED];
        let on_coming_slip = shift
            .target
            .map_or(0.0, |g| self.x[ix::TURBINE_SPEED] - b.gear_ratios[g] * w_o);
        let c = shift.command(
            &self.params.shift,
            &shift::Situation {
                holding_nm: self.params.clutch_capacity_nm,
                ratios: b.gear_ratios,
                t_s: self.time_s,
                sync_inertia_kgm2: sync_inertia,
                output_speed_rad_s: w_o,
                on_coming_slip_rad_s: on_coming_slip,
                engine_coupled: self.lockup_locked,
                input_torque_now_nm: self.last.gearbox_input_torque_nm,
            },
        );
        (c.paths, c.intervention_nm)
    }

    /// One evaluation at the current state with the current controls.
    fn evaluate(&self) -> (StateVector, Internals) {
        let (mode, drive) = self.drive(self.current_paths());
        self.model.derivative(&self.x, mode, &drive)
    }

    /// Advances one communication step of `step_s` with `inputs` held.
    pub fn do_step(&mut self, inputs: DrivelineInputs, step_s: f64) -> Result<(), PlantError> {
        check_inputs(&inputs)?;
        check("communication step", step_s, "> 0", |h| h > 0.0)?;
        self.inputs = inputs;
        match gear_index(inputs.gear_request) {
            Some(g) => {
                let torque = self.last.gearbox_input_torque_nm;
                self.shift.request(g, self.time_s, torque);
            }
            None => self.ignored.gear_out_of_range = true,
        }
        // A step a rounding error longer than a whole number of sub-steps (a master's
        // t_{k+1} − t_k) keeps that number: the sub-steps then do not depend on how the
        // importer keeps time.
        let n = (step_s / self.sub_step_limit_s * (1.0 - 1e-9))
            .ceil()
            .max(1.0);
        let h = step_s / n;
        // `n` is at most step/1e-9: far below u64's range for any step an FMU takes.
        let count = n as u64;
        let start = self.time_s;
        for k in 0..count {
            self.sub_step(h);
            self.time_s = if k + 1 == count {
                start + step_s
            } else {
                start + (k + 1) as f64 * h
            };
            self.update_sensors()?;
        }
        self.last = self.evaluate().1;
        Ok(())
    }

    /// One RK4 sub-step of `h` with the mode and controls held, then the mode changes it ends
    /// with (locking, breaking loose).
    fn sub_step(&mut self, h: f64) {
        let mut shift = self.shift;
        let (paths, intervention) = self.command(&mut shift);
        self.shift = shift;
        self.intervention_nm = intervention;
        let ramp = if self.inputs.lockup_command {
            self.params.lockup.capacity_nm * h / self.params.lockup.engage_time_s
        } else {
            -self.params.lockup.capacity_nm * h / self.params.lockup.release_time_s
        };
        self.lockup_capacity_nm =
            (self.lockup_capacity_nm + ramp).clamp(0.0, self.params.lockup.capacity_nm);
        self.break_loose(paths);
        let (mode, drive) = self.drive(paths);
        let slips_before = self.slips();
        self.x = rk4(&self.model, &self.x, mode, &drive, h);
        self.lock_on_zero_slip(&drive, slips_before);
        let (mode, drive) = self.drive(paths);
        let now = self.model.derivative(&self.x, mode, &drive).1;
        self.line_pressure_pa = self
            .params
            .oil_pump
            .line_pressure_pa(now.gearbox_input_torque_nm);
        self.last = now;
    }

    /// Locked clutches whose torque exceeds their capacity start slipping in its direction.
    fn break_loose(&mut self, paths: [Option<Path>; 2]) {
        for _ in 0..3 {
            let (mode, drive) = self.drive(paths);
            let (_, n) = self.model.derivative(&self.x, mode, &drive);
            let mut changed = false;
            if let Some(k) = mode.locked_path
                && let Some(path) = drive.paths[k]
                && n.path_torque_nm[k].abs() > path.capacity_nm
            {
                self.path_slip_signs[path.gear_index] = sign(n.path_torque_nm[k]);
                self.locked_gear = None;
                changed = true;
            }
            if self.lockup_locked && n.lockup_torque_nm.abs() > self.lockup_capacity_nm {
                self.lockup_slip_sign = sign(n.lockup_torque_nm);
                self.lockup_locked = false;
                changed = true;
            }
            if !changed {
                break;
            }
        }
    }

    /// The slips `ω_e − ω_t` and `ω_t − i_g·ω_o` of every gear.
    fn slips(&self) -> (f64, [f64; 8]) {
        let b = &self.model.bodies;
        let mut paths = [0.0; 8];
        for (g, slip) in paths.iter_mut().enumerate() {
            *slip = self.x[ix::TURBINE_SPEED] - b.gear_ratios[g] * self.x[ix::OUTPUT_SPEED];
        }
        (self.x[ix::ENGINE_SPEED] - self.x[ix::TURBINE_SPEED], paths)
    }

    /// Slipping clutches with capacity whose slip changed sign lock (momentum-conserving
    /// impulse, its energy booked as the clutch's loss); a new slip sign is held otherwise.
    fn lock_on_zero_slip(&mut self, drive: &Drive, before: (f64, [f64; 8])) {
        let (lockup_after, paths_after) = self.slips();
        if !self.lockup_locked
            && drive.lockup_capacity_nm > 0.0
            && (sign(lockup_after) != sign(before.0) || lockup_after == 0.0)
        {
            self.snap_lockup();
            self.lockup_locked = true;
        }
        if !self.lockup_locked {
            self.lockup_slip_sign = sign(self.x[ix::ENGINE_SPEED] - self.x[ix::TURBINE_SPEED]);
        }
        for path in drive.paths.iter().flatten() {
            let g = path.gear_index;
            if self.locked_gear == Some(g) {
                continue;
            }
            let crossed = sign(paths_after[g]) != sign(before.1[g]) || paths_after[g] == 0.0;
            if self.locked_gear.is_none() && path.capacity_nm > 0.0 && crossed {
                self.snap_path(g);
                self.locked_gear = Some(g);
                if self.shift.target == Some(g) {
                    self.shift.on_coming_locked(self.time_s, path.capacity_nm);
                }
            } else {
                self.path_slip_signs[g] = sign(paths_after[g]);
            }
        }
    }

    /// Makes `ω_t = i_g·ω_o` by the impulse between the upstream side and the output.
    fn snap_path(&mut self, g: usize) {
        let b = self.model.bodies;
        let ratio = b.gear_ratios[g];
        let before = self.model.stored_energy_j(&self.x);
        let j_up = if self.lockup_locked {
            b.engine_kgm2 + b.turbine_kgm2
        } else {
            b.turbine_kgm2
        };
        let slip = self.x[ix::TURBINE_SPEED] - ratio * self.x[ix::OUTPUT_SPEED];
        let impulse = slip / (1.0 / j_up + ratio * ratio / b.output_kgm2);
        self.x[ix::TURBINE_SPEED] -= impulse / j_up;
        if self.lockup_locked {
            self.x[ix::ENGINE_SPEED] = self.x[ix::TURBINE_SPEED];
        }
        self.x[ix::OUTPUT_SPEED] += ratio * impulse / b.output_kgm2;
        self.x[ix::OUTPUT_SPEED] = self.x[ix::TURBINE_SPEED] / ratio;
        self.x[ix::ENERGY + 6] += before - self.model.stored_energy_j(&self.x);
    }

    /// Makes `ω_e = ω_t` by the impulse between the engine and the turbine side.
    fn snap_lockup(&mut self) {
        let b = self.model.bodies;
        let before = self.model.stored_energy_j(&self.x);
        let locked_ratio = self.locked_gear.map(|g| b.gear_ratios[g]);
        let j_turbine = b.turbine_kgm2 + locked_ratio.map_or(0.0, |i| b.output_kgm2 / (i * i));
        let slip = self.x[ix::ENGINE_SPEED] - self.x[ix::TURBINE_SPEED];
        let impulse = slip / (1.0 / b.engine_kgm2 + 1.0 / j_turbine);
        self.x[ix::ENGINE_SPEED] -= impulse / b.engine_kgm2;
        self.x[ix::TURBINE_SPEED] = self.x[ix::ENGINE_SPEED];
        if let Some(i) = locked_ratio {
            self.x[ix::OUTPUT_SPEED] = self.x[ix::TURBINE_SPEED] / i;
        }
        self.x[ix::ENERGY + 5] += before - self.model.stored_energy_j(&self.x);
    }

    /// The engine speed at which the open converter takes the engine's net torque with the
    /// turbine at its current speed (bisection: the pump torque rises with engine speed).
    fn converter_equilibrium(&self) -> f64 {
        let w_t = self.x[ix::TURBINE_SPEED];
        let theta = self.x[ix::OIL_TEMPERATURE];
        let l = &self.model.losses;
        let net = |w_e: f64| {
            let (tau_p, _) = l.converter.torques_nm(w_e, w_t);
            let pump = l.pump_scale * l.pump.torque_nm(w_e, self.line_pressure_pa, theta);
            self.inputs.true_crankshaft_torque_nm - self.params.accessory_torque_nm - pump - tau_p
        };
        let (mut lo, mut hi) = (0.0, 1000.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if net(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        0.5 * (lo + hi)
    }

    /// The twist for which the output and the wheels accelerate alike (bisection on the shaft
    /// torque: the mismatch falls as the shaft torque rises).
    fn balanced_twist(&mut self) -> f64 {
        let b = self.model.bodies;
        let mismatch = |plant: &mut Self, torque: f64| {
            plant.x[ix::TWIST] = torque / b.shaft_stiffness_nm_per_rad;
            let (dx, _) = plant.evaluate();
            dx[ix::OUTPUT_SPEED] / b.final_drive_ratio - dx[ix::WHEEL_SPEED]
        };
        let (mut lo, mut hi) = (-20_000.0, 20_000.0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mismatch(self, mid) > 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        0.5 * (lo + hi) / b.shaft_stiffness_nm_per_rad
    }

    /// Feeds the hub sensors the shaft torque, the wheel angle and their temperature now.
    fn update_sensors(&mut self) -> Result<(), PlantError> {
        let half = self.last.wheel_torque_nm / 2.0;
        let angle = self.x[ix::WHEEL_ANGLE];
        let temperature = self.params.ambient_temperature_k;
        let [left, right] = &mut self.sensors;
        left.update(self.time_s, half, angle, temperature)?;
        right.update(self.time_s, -half, angle, temperature)?;
        let gear = self.gear();
        self.bus
            .update(self.time_s, &self.x, gear, self.lockup_locked)
    }

    /// The outputs at the current time.
    pub fn outputs(&self) -> DrivelineOutputs {
        self.outputs_with(self.inputs.true_crankshaft_torque_nm)
    }

    /// The outputs at the current state with the crankshaft torque `torque_nm` (an importer
    /// may set a new one before reading the outputs: the internal torques follow it at once).
    pub fn outputs_with(&self, torque_nm: f64) -> DrivelineOutputs {
        let n = if torque_nm.to_bits() == self.inputs.true_crankshaft_torque_nm.to_bits() {
            self.last
        } else {
            let mut plant = self.clone();
            plant.inputs.true_crankshaft_torque_nm = torque_nm;
            plant.evaluate().1
        };
        let b = &self.model.bodies;
        DrivelineOutputs {
            wheel_torque_left_nm: self.sensors[0].value(),
            wheel_torque_right_nm: self.sensors[1].value(),
            engine_speed_rad_s: self.x[ix::ENGINE_SPEED],
            turbine_speed_rad_s: self.x[ix::TURBINE_SPEED],
            gearbox_output_speed_rad_s: self.x[ix::OUTPUT_SPEED],
            gear: self.gear(),
            oil_temperature_k: self.x[ix::OIL_TEMPERATURE],
            lockup_closed: self.lockup_locked,
            vehicle_speed_m_s: self.x[ix::WHEEL_SPEED] * b.tyre_radius_m,
            shift_phase: self.shift.phase.number(),
            torque_intervention_nm: self.intervention_nm,
            gearbox_loss_nm: n.spin_loss_nm + n.path_mesh_loss_nm.iter().sum::<f64>(),
            bus: self.bus.values(),
            oil_pump_input_torque_nm: torque_nm
                - self.params.accessory_torque_nm
                - b.engine_kgm2 * n.engine_acceleration_rad_s2,
            internals: n,
        }
    }
}

/// The two hub sensors of `params` (its unit's gains and offsets included), seeded as
/// measurement channels 0 (left) and 1 (right) of `seed`.
fn hub_sensors(params: &DrivelineParams) -> Result<[TorqueSensor; 2], PlantError> {
    let sensor = params.sensor_of_unit();
    Ok([
        TorqueSensor::new(sensor.hub(false), channel_seed(sensor.seed, 0))?,
        TorqueSensor::new(sensor.hub(true), channel_seed(sensor.seed, 1))?,
    ])
}

fn check_inputs(inputs: &DrivelineInputs) -> Result<(), PlantError> {
    check(
        "trueCrankshaftTorque",
        inputs.true_crankshaft_torque_nm,
        "a finite number",
        |_| true,
    )?;
    check("brakeTorque", inputs.brake_torque_nm, ">= 0", |v| v >= 0.0)
}

/// One classic RK4 step of `h` with `mode` and `drive` held.
fn rk4(model: &Model, x: &StateVector, mode: Mode, drive: &Drive, h: f64) -> StateVector {
    let f = |x: &StateVector| model.derivative(x, mode, drive).0;
    let add = |x: &StateVector, k: &StateVector, s: f64| {
        let mut y = *x;
        for (y, k) in y.iter_mut().zip(k) {
            *y += s * k;
        }
        y
    };
    let k1 = f(x);
    let k2 = f(&add(x, &k1, h / 2.0));
    let k3 = f(&add(x, &k2, h / 2.0));
    let k4 = f(&add(x, &k3, h));
    let mut y = *x;
    for i in 0..ix::LEN {
        y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    y
}

#[cfg(test)]
mod tests;
