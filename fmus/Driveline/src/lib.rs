//! `Driveline.fmu`: the driveline, vehicle and wheel torque sensors of
//! [`crankcheck_plant::driveline`] as an FMI 2.0 Co-Simulation FMU.
//!
//! A thin adapter: the variable table is in [`variables`], the FMI side in
//! `crankcheck_fmi2_export`. Parameters are fixed; `fmi2ExitInitializationMode` validates them
//! (a bad one is named) and builds the plant from the inputs set during initialization (gear,
//! lock-up, crankshaft torque: the half-shaft starts pre-twisted so that nothing shuffles at
//! the start). The two `table.*` parameters are kept for existing parameter sets and not used:
//! the losses are physical models.
//!
//! Timing: `fmi2DoStep(t_k, h)` integrates with the inputs held (RK4 sub-steps of at most
//! `solver.maxStepSize`) and samples the sensors at `t_k + h`. The speeds, the oil temperature,
//! the sensor signals and `trueWheelTorque` are functions of the state; the other `true…`
//! torques (and `trueEngineAcceleration`) depend directly on `trueCrankshaftTorque` as last
//! set (declared in ModelStructure).

pub mod variables;

use crankcheck_fmi2_export::{
    InstantiateContext, Logger, Model, ModelError, Reader, StepOutcome, Variable, Warnings, Writer,
    export_fmi2,
};
use crankcheck_plant::PlantError;
use crankcheck_plant::driveline::{
    Driveline, DrivelineInputs, DrivelineOutputs, DrivelineParams, IgnoredCommands,
};
use crankcheck_plant::variation::UnitVariation;
use std::path::{Path, PathBuf};
use variables as v;

/// The GUID of modelDescription/Driveline.xml.
pub const GUID: &str = "{5d0f3a52-8e61-4b7c-a9d2-2f4c6b8e1a07}";

/// The Driveline FMU instance.
#[derive(Debug)]
pub struct DrivelineFmu {
    resources: Option<PathBuf>,
    params: DrivelineParams,
    seed: i32,
    /// `unitSeed`: 0 the nominal car, else a unit drawn from it.
    unit_seed: i32,
    tables: [String; 2],
    inputs: DrivelineInputs,
    plant: Option<Driveline>,
    start_time_s: f64,
    warned: IgnoredCommands,
    /// The outputs for the crankshaft torque they were computed with; cleared whenever the
    /// state, an input or a parameter changes (every `set_*`, `fmi2DoStep`, the end of
    /// initialization, a reset, a restored state).
    cached: Option<OutputValues>,
}

/// Every output at one state and crankshaft torque, laid out by value reference, so that a
/// read of many outputs is one evaluation of the plant and one index per variable.
#[derive(Debug, Clone, Copy)]
struct OutputValues {
    /// `trueCrankshaftTorque` (its bits) the values were computed with.
    torque_bits: u64,
    /// The Real outputs at their value references (unused slots 0).
    reals: [f64; REAL_SLOTS],
    gear: i32,
    shift_phase: i32,
    can_gear: i32,
    can_lockup_closed: bool,
    lockup_closed: bool,
    table_clamped: bool,
}

/// Value references below this one index [`OutputValues::reals`].
const REAL_SLOTS: usize = v::CAN_OIL_TEMPERATURE as usize + 1;

/// The value references of the Real outputs, one bit each.
const REAL_OUTPUTS: u128 = {
    let mut mask = 0u128;
    let mut vr = v::WHEEL_TORQUE_LEFT;
    while vr <= v::TRUE_WHEEL_TORQUE {
        if vr != v::GEAR && vr != v::LOCKUP_CLOSED {
            mask |= 1 << vr;
        }
        vr += 1;
    }
    let mut vr = v::TORQUE_INTERVENTION;
    while vr <= v::TRUE_STORED_ENERGY {
        mask |= 1 << vr;
        vr += 1;
    }
    mask |= 1 << v::CAN_ENGINE_SPEED;
    mask |= 1 << v::CAN_TURBINE_SPEED;
    mask |= 1 << v::CAN_GEARBOX_OUTPUT_SPEED;
    mask |= 1 << v::CAN_OIL_TEMPERATURE;
    mask
};

/// The slot of a Real output in [`OutputValues::reals`].
#[inline(always)]
fn real_output_slot(vr: u32) -> Option<usize> {
    (vr < u128::BITS && REAL_OUTPUTS >> vr & 1 == 1).then_some(vr as usize)
}

impl OutputValues {
    fn new(torque_bits: u64, o: &DrivelineOutputs, energy: &EnergyFigures) -> Self {
        let i = &o.internals;
        let mut reals = [0.0; REAL_SLOTS];
        for (vr, value) in [
            (v::WHEEL_TORQUE_LEFT, o.wheel_torque_left_nm),
            (v::WHEEL_TORQUE_RIGHT, o.wheel_torque_right_nm),
            (v::ENGINE_SPEED, o.engine_speed_rad_s),
            (v::TURBINE_SPEED, o.turbine_speed_rad_s),
            (v::GEARBOX_OUTPUT_SPEED, o.gearbox_output_speed_rad_s),
            (v::OIL_TEMPERATURE, o.oil_temperature_k),
            (v::VEHICLE_SPEED, o.vehicle_speed_m_s),
            (v::TRUE_ENGINE_ACCELERATION, i.engine_acceleration_rad_s2),
            (v::TRUE_OIL_PUMP_INPUT_TORQUE, o.oil_pump_input_torque_nm),
            (v::TRUE_OIL_PUMP_LOSS, i.pump_drive_torque_nm),
            (v::TRUE_GEARBOX_INPUT_TORQUE, i.gearbox_input_torque_nm),
            (v::TRUE_GEARBOX_LOSS, o.gearbox_loss_nm),
            (v::TRUE_GEARBOX_OUTPUT_TORQUE, i.gearbox_output_torque_nm),
            (v::TRUE_WHEEL_TORQUE, i.wheel_torque_nm),
            (v::TORQUE_INTERVENTION, o.torque_intervention_nm),
            (v::TRUE_CONVERTER_PUMP_TORQUE, i.converter_pump_torque_nm),
            (
                v::TRUE_CONVERTER_TURBINE_TORQUE,
                i.converter_turbine_torque_nm,
            ),
            (v::TRUE_LOCKUP_CLUTCH_TORQUE, i.lockup_torque_nm),
            (v::TRUE_FINAL_DRIVE_LOSS, i.final_drive_loss_nm),
            (v::TRUE_TURBINE_ACCELERATION, i.turbine_acceleration_rad_s2),
            (v::TRUE_ENGINE_WORK, energy.engine_work_j),
            (v::TRUE_DISSIPATED_ENERGY, energy.dissipated_j),
            (v::TRUE_STORED_ENERGY, energy.stored_j),
            (v::CAN_ENGINE_SPEED, o.bus.speeds_rad_s[0]),
            (v::CAN_TURBINE_SPEED, o.bus.speeds_rad_s[1]),
            (v::CAN_GEARBOX_OUTPUT_SPEED, o.bus.speeds_rad_s[2]),
            (v::CAN_OIL_TEMPERATURE, o.bus.oil_temperature_k),
        ] {
            reals[vr as usize] = value;
        }
        Self {
            torque_bits,
            reals,
            gear: o.gear,
            shift_phase: o.shift_phase,
            can_gear: o.bus.gear,
            can_lockup_closed: o.bus.lockup_closed,
            lockup_closed: o.lockup_closed,
            table_clamped: false,
        }
    }
}

/// The energy outputs [J].
#[derive(Debug, Clone, Copy)]
struct EnergyFigures {
    engine_work_j: f64,
    dissipated_j: f64,
    stored_j: f64,
}

impl EnergyFigures {
    fn of(plant: &Driveline) -> Self {
        let e = plant.energy();
        Self {
            engine_work_j: e.engine_j,
            dissipated_j: e.spent_j(),
            stored_j: plant.stored_energy_j(),
        }
    }
}

/// A Real variable other than an output: the input or a parameter.
fn input_or_parameter(
    inputs: &DrivelineInputs,
    params: &mut DrivelineParams,
    vr: u32,
) -> Result<f64, ModelError> {
    if vr == v::TRUE_CRANKSHAFT_TORQUE {
        return Ok(inputs.true_crankshaft_torque_nm);
    }
    if vr == v::BRAKE_TORQUE {
        return Ok(inputs.brake_torque_nm);
    }
    match v::real_parameter(params, vr) {
        Some(x) => Ok(*x),
        None => Err(ModelError::UnknownValueReference(vr)),
    }
}

fn plant_error(error: PlantError) -> ModelError {
    match error {
        PlantError::Parameter {
            name,
            expected,
            actual,
        } => ModelError::parameter(name, format!("expected {expected}, got {actual}")),
        other => ModelError::other(other.to_string()),
    }
}

impl DrivelineFmu {
    fn fresh(resources: Option<PathBuf>) -> Self {
        let params = DrivelineParams::default();
        Self {
            resources,
            seed: params.sensor.seed as i32,
            unit_seed: 0,
            params,
            tables: v::TABLE_FILES.map(str::to_owned),
            inputs: DrivelineInputs {
                true_crankshaft_torque_nm: v::START_CRANKSHAFT_TORQUE_NM,
                gear_request: v::START_GEAR,
                lockup_command: true,
                brake_torque_nm: 0.0,
            },
            plant: None,
            start_time_s: 0.0,
            warned: IgnoredCommands::default(),
            cached: None,
        }
    }

    fn parameters(&self) -> DrivelineParams {
        let mut params = self.params.clone();
        params.sensor.seed = u64::from(self.seed as u32);
        params.unit = UnitVariation::draw(self.unit_seed as u32);
        params
    }

    fn build(&mut self) -> Result<Driveline, ModelError> {
        Driveline::new(self.parameters(), self.start_time_s, self.inputs).map_err(plant_error)
    }

    /// The outputs at the current state and inputs, computed into the cache unless it
    /// holds them already.
    #[inline(always)]
    fn outputs(&mut self) -> Result<&OutputValues, ModelError> {
        let bits = self.inputs.true_crankshaft_torque_nm.to_bits();
        if self.cached.as_ref().is_none_or(|c| c.torque_bits != bits) {
            self.compute_outputs()?;
        }
        self.cached
            .as_ref()
            .ok_or_else(|| ModelError::other("no outputs"))
    }

    /// Fills the cache of [`DrivelineFmu::outputs`].
    #[inline(never)]
    fn compute_outputs(&mut self) -> Result<(), ModelError> {
        let tau_c = self.inputs.true_crankshaft_torque_nm;
        let plant = self.current()?;
        let outputs = OutputValues::new(
            tau_c.to_bits(),
            &plant.outputs_with(tau_c),
            &EnergyFigures::of(&plant),
        );
        self.cached = Some(outputs);
        Ok(())
    }

    /// The Boolean variable `vr`.
    fn boolean(&mut self, vr: u32) -> Result<bool, ModelError> {
        match vr {
            v::LOCKUP_COMMAND => Ok(self.inputs.lockup_command),
            v::LOCKUP_CLOSED => Ok(self.outputs()?.lockup_closed),
            v::CAN_LOCKUP_CLOSED => Ok(self.outputs()?.can_lockup_closed),
            v::TRUE_TABLE_CLAMPED => Ok(self.outputs()?.table_clamped),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    /// The plant, or (during initialization) one built from the current values.
    fn current(&mut self) -> Result<std::borrow::Cow<'_, Driveline>, ModelError> {
        if self.plant.is_some() {
            return Ok(std::borrow::Cow::Borrowed(
                self.plant
                    .as_ref()
                    .ok_or_else(|| ModelError::other("no plant"))?,
            ));
        }
        Ok(std::borrow::Cow::Owned(self.build()?))
    }
}

impl Model for DrivelineFmu {
    const MODEL_IDENTIFIER: &'static str = "Driveline";
    const GUID: &'static str = GUID;

    fn variables() -> Vec<Variable> {
        v::table()
    }

    fn instantiate(context: &InstantiateContext<'_>, _log: &Logger) -> Result<Self, ModelError> {
        Ok(Self::fresh(context.resources.map(Path::to_path_buf)))
    }

    fn setup_experiment(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        self.start_time_s = start_time;
        self.cached = None;
        Ok(())
    }

    fn exit_initialization_mode(&mut self, log: &Logger) -> Result<Warnings, ModelError> {
        let plant = self.build()?;
        log.info(&format!(
            "Driveline: gear {}, engine speed {:.3} rad/s at t = {}",
            plant.gear(),
            plant.outputs().engine_speed_rad_s,
            self.start_time_s
        ));
        self.plant = Some(plant);
        self.cached = None;
        Ok(Vec::new())
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError> {
        match real_output_slot(vr) {
            Some(slot) => Ok(self.outputs()?.reals[slot]),
            None => input_or_parameter(&self.inputs, &mut self.params, vr),
        }
    }

    /// At most one evaluation of the outputs for every variable of the call (none if they
    /// are cached), then one index per output.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ModelError> {
        if vrs.iter().any(|&vr| real_output_slot(vr).is_some()) {
            self.outputs()?;
        }
        let Self {
            cached,
            inputs,
            params,
            ..
        } = self;
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = match (real_output_slot(*vr), cached.as_ref()) {
                (Some(slot), Some(outputs)) => outputs.reals[slot],
                (Some(_), None) => return Err(ModelError::other("no outputs")),
                (None, _) => input_or_parameter(inputs, params, *vr)?,
            };
        }
        Ok(())
    }

    fn set_real(&mut self, vr: u32, value: f64, _log: &Logger) -> Result<(), ModelError> {
        self.cached = None;
        if vr == v::TRUE_CRANKSHAFT_TORQUE {
            if !value.is_finite() {
                return Err(ModelError::other(format!(
                    "trueCrankshaftTorque must be finite, was {value}"
                )));
            }
            self.inputs.true_crankshaft_torque_nm = value;
            return Ok(());
        }
        if vr == v::BRAKE_TORQUE {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ModelError::other(format!(
                    "brakeTorque must be finite and >= 0, was {value}"
                )));
            }
            self.inputs.brake_torque_nm = value;
            return Ok(());
        }
        match v::real_parameter(&mut self.params, vr) {
            Some(slot) => {
                *slot = value;
                Ok(())
            }
            None => Err(ModelError::UnknownValueReference(vr)),
        }
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, ModelError> {
        match vr {
            v::GEAR_REQUEST => Ok(self.inputs.gear_request),
            v::SEED => Ok(self.seed),
            v::UNIT_SEED => Ok(self.unit_seed),
            v::GEAR => Ok(self.outputs()?.gear),
            v::SHIFT_PHASE => Ok(self.outputs()?.shift_phase),
            v::CAN_GEAR => Ok(self.outputs()?.can_gear),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32, _log: &Logger) -> Result<(), ModelError> {
        self.cached = None;
        match vr {
            v::GEAR_REQUEST => self.inputs.gear_request = value,
            v::SEED => self.seed = value,
            v::UNIT_SEED => self.unit_seed = value,
            other => return Err(ModelError::UnknownValueReference(other)),
        }
        Ok(())
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, ModelError> {
        self.boolean(vr)
    }

    fn get_booleans(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), ModelError> {
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = self.boolean(*vr)?;
        }
        Ok(())
    }

    fn set_boolean(&mut self, vr: u32, value: bool, _log: &Logger) -> Result<(), ModelError> {
        self.cached = None;
        match vr {
            v::LOCKUP_COMMAND => {
                self.inputs.lockup_command = value;
                Ok(())
            }
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn get_string(&mut self, vr: u32) -> Result<String, ModelError> {
        match vr {
            v::TABLE_GEARBOX_LOSS => Ok(self.tables[0].clone()),
            v::TABLE_OIL_PUMP_LOSS => Ok(self.tables[1].clone()),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn set_string(&mut self, vr: u32, value: &str, _log: &Logger) -> Result<(), ModelError> {
        self.cached = None;
        match vr {
            v::TABLE_GEARBOX_LOSS => self.tables[0] = value.to_owned(),
            v::TABLE_OIL_PUMP_LOSS => self.tables[1] = value.to_owned(),
            other => return Err(ModelError::UnknownValueReference(other)),
        }
        Ok(())
    }

    fn do_step(
        &mut self,
        _current_time: f64,
        step: f64,
        log: &Logger,
    ) -> Result<StepOutcome, ModelError> {
        let inputs = self.inputs;
        let plant = self
            .plant
            .as_mut()
            .ok_or_else(|| ModelError::other("fmi2DoStep before initialization"))?;
        self.cached = None;
        plant.do_step(inputs, step).map_err(plant_error)?;
        let ignored = plant.ignored_commands();
        if ignored.gear_out_of_range && !self.warned.gear_out_of_range {
            log.warning(&format!(
                "gearRequest {} is not a forward gear 1..=8: ignored, gear {} stays engaged",
                inputs.gear_request,
                plant.gear()
            ));
        }
        self.warned = ignored;
        Ok(StepOutcome::Complete)
    }

    fn reset(&mut self) -> Result<(), ModelError> {
        *self = Self::fresh(self.resources.take());
        Ok(())
    }

    fn state(&self) -> Vec<u8> {
        let mut w = Writer::new();
        let mut params = self.params.clone();
        for (vr, ..) in v::real_parameters() {
            w.f64(v::real_parameter(&mut params, vr).map_or(f64::NAN, |x| *x));
        }
        w.u32(self.seed as u32).u32(self.unit_seed as u32);
        for table in &self.tables {
            w.bytes(table.as_bytes());
        }
        w.f64(self.inputs.true_crankshaft_torque_nm)
            .u32(self.inputs.gear_request as u32)
            .bool(self.inputs.lockup_command)
            .f64(self.inputs.brake_torque_nm)
            .f64(self.start_time_s)
            .bool(self.warned.gear_out_of_range);
        match &self.plant {
            Some(plant) => {
                let words = plant.save();
                w.bool(true).u64(words.len() as u64);
                for word in words {
                    w.u64(word);
                }
            }
            None => {
                w.bool(false);
            }
        }
        w.finish()
    }

    fn set_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let bad = ModelError::Other;
        let mut r = Reader::new(bytes);
        let mut params = DrivelineParams::default();
        for (vr, ..) in v::real_parameters() {
            let value = r.f64("a real parameter").map_err(bad)?;
            if let Some(slot) = v::real_parameter(&mut params, vr) {
                *slot = value;
            }
        }
        let seed = r.u32("seed").map_err(bad)? as i32;
        let unit_seed = r.u32("unitSeed").map_err(bad)? as i32;
        let mut tables: [String; 2] = Default::default();
        for table in &mut tables {
            let len = r.u64("a table name length").map_err(bad)? as usize;
            let text = r.take(len, "a table name").map_err(bad)?;
            *table = String::from_utf8(text.to_vec())
                .map_err(|_| bad("a table name is not UTF-8".into()))?;
        }
        let inputs = DrivelineInputs {
            true_crankshaft_torque_nm: r.f64("trueCrankshaftTorque").map_err(bad)?,
            gear_request: r.u32("gearRequest").map_err(bad)? as i32,
            lockup_command: r.bool("lockupCommand").map_err(bad)?,
            brake_torque_nm: r.f64("brakeTorque").map_err(bad)?,
        };
        let start_time_s = r.f64("the start time").map_err(bad)?;
        let warned = IgnoredCommands {
            gear_out_of_range: r.bool("a warning flag").map_err(bad)?,
        };
        let words = if r.bool("the plant flag").map_err(bad)? {
            let count = r.u64("the plant's word count").map_err(bad)?;
            if count > 4096 {
                return Err(bad(format!(
                    "the plant's word count is {count}, at most 4096"
                )));
            }
            let mut words = Vec::with_capacity(count as usize);
            for _ in 0..count {
                words.push(r.u64("a plant word").map_err(bad)?);
            }
            Some(words)
        } else {
            None
        };
        r.finish().map_err(bad)?;
        self.params = params;
        self.seed = seed;
        self.unit_seed = unit_seed;
        self.tables = tables;
        self.start_time_s = start_time_s;
        self.warned = warned;
        self.plant = None;
        self.cached = None;
        self.inputs = inputs;
        if let Some(words) = words {
            // Rebuild with the saved parameters (in any valid gear), then restore the state.
            let requested = self.inputs.gear_request;
            if !(1..=8).contains(&requested) {
                self.inputs.gear_request = 1;
            }
            let built = self.build();
            self.inputs.gear_request = requested;
            let mut plant = built?;
            plant.load(&words).map_err(plant_error)?;
            self.plant = Some(plant);
        }
        Ok(())
    }
}

export_fmi2!(DrivelineFmu);
