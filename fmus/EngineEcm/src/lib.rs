//! `EngineEcm.fmu`: the engine and ECM of [`crankcheck_plant::engine_ecm`] as an FMI 2.0
//! Co-Simulation FMU.
//!
//! Inputs `torqueRequest` (≤ 0 N·m: fuel cut), `engineSpeed` and `torqueIntervention` (the
//! gearbox control's torque reduction request, ≥ 0); outputs `trueCrankshaftTorque`
//! (first-order lag to min(request, full load), or minus the fuel-cut drag, less the spark
//! retard's reduction) and `referenceTorque` (the ECM's modeled torque with gain error, offset,
//! VVT step, friction-model error, its own model lag and intervention error, carried by a CAN
//! signal: cycle `ecm.canCycle`, resolution `ecm.canResolution`, delay `ecm.canDelay`, jitter
//! `ecm.canJitter`; with a fixed step `h = ecm.canCycle`, no jitter, resolution 0 and
//! `ecm.canDelay = m·h`, `referenceTorque` at `t_k` is the undelayed model at `t_{k−m}`).
//! Both outputs are functions of the state only (no direct feedthrough), so a loop through
//! the Driveline's `engineSpeed` is not algebraic. The inputs are held over each step.

pub mod variables;

use crankcheck_fmi2_export::{
    InstantiateContext, Logger, Model, ModelError, Reader, StepOutcome, Variable, Warnings, Writer,
    export_fmi2,
};
use crankcheck_plant::PlantError;
use crankcheck_plant::engine_ecm::{
    EngineEcm, EngineEcmInputs, EngineEcmParams, EngineEcmSnapshot, initial_torque_nm,
};
use crankcheck_plant::measurement::CanState;
use crankcheck_plant::variation::UnitVariation;
use variables::parameter;
pub use variables::{
    ENGINE_SPEED, PARAMETERS, REFERENCE_TORQUE, SEED, START_ENGINE_SPEED_RAD_S,
    START_TORQUE_INTERVENTION_NM, START_TORQUE_REQUEST_NM, TORQUE_INTERVENTION, TORQUE_REQUEST,
    TRUE_CRANKSHAFT_TORQUE, UNIT_SEED,
};

/// The GUID of modelDescription/EngineEcm.xml.
pub const GUID: &str = "{b3e1c7d4-2a9f-4e58-8c06-7f1d2e9a4b63}";

/// The EngineEcm FMU instance.
#[derive(Debug)]
pub struct EngineEcmFmu {
    params: EngineEcmParams,
    /// `unitSeed`: 0 the nominal car, else a unit drawn from it.
    unit_seed: u32,
    inputs: EngineEcmInputs,
    model: Option<EngineEcm>,
    start_time_s: f64,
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

impl EngineEcmFmu {
    fn fresh() -> Self {
        Self {
            params: EngineEcmParams::default(),
            unit_seed: 0,
            inputs: EngineEcmInputs {
                torque_request_nm: START_TORQUE_REQUEST_NM,
                engine_speed_rad_s: START_ENGINE_SPEED_RAD_S,
                torque_intervention_nm: START_TORQUE_INTERVENTION_NM,
            },
            model: None,
            start_time_s: 0.0,
        }
    }

    /// The parameters with the unit's deviations (`unitSeed`) on top.
    fn unit_params(&self) -> EngineEcmParams {
        self.params.for_unit(&UnitVariation::draw(self.unit_seed))
    }

    fn current(&self) -> Result<std::borrow::Cow<'_, EngineEcm>, ModelError> {
        match &self.model {
            Some(model) => Ok(std::borrow::Cow::Borrowed(model)),
            None => EngineEcm::new(self.unit_params(), self.start_time_s, self.inputs)
                .map(std::borrow::Cow::Owned)
                .map_err(plant_error),
        }
    }
}

impl Model for EngineEcmFmu {
    const MODEL_IDENTIFIER: &'static str = "EngineEcm";
    const GUID: &'static str = GUID;

    fn variables() -> Vec<Variable> {
        variables::table()
    }

    fn instantiate(_context: &InstantiateContext<'_>, _log: &Logger) -> Result<Self, ModelError> {
        Ok(Self::fresh())
    }

    fn setup_experiment(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        self.start_time_s = start_time;
        Ok(())
    }

    fn exit_initialization_mode(&mut self, _log: &Logger) -> Result<Warnings, ModelError> {
        self.model = Some(
            EngineEcm::new(self.unit_params(), self.start_time_s, self.inputs)
                .map_err(plant_error)?,
        );
        Ok(Vec::new())
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError> {
        match vr {
            TORQUE_REQUEST => Ok(self.inputs.torque_request_nm),
            ENGINE_SPEED => Ok(self.inputs.engine_speed_rad_s),
            TORQUE_INTERVENTION => Ok(self.inputs.torque_intervention_nm),
            TRUE_CRANKSHAFT_TORQUE => Ok(match &self.model {
                Some(model) => model.true_crankshaft_torque_nm(),
                None => initial_torque_nm(self.inputs),
            }),
            REFERENCE_TORQUE => Ok(self.current()?.reference_torque_nm()),
            other => parameter(&mut self.params, other)
                .map(|x| *x)
                .ok_or(ModelError::UnknownValueReference(other)),
        }
    }

    fn set_real(&mut self, vr: u32, value: f64, _log: &Logger) -> Result<(), ModelError> {
        let slot = match vr {
            TORQUE_REQUEST => &mut self.inputs.torque_request_nm,
            ENGINE_SPEED => &mut self.inputs.engine_speed_rad_s,
            TORQUE_INTERVENTION => &mut self.inputs.torque_intervention_nm,
            other => parameter(&mut self.params, other)
                .ok_or(ModelError::UnknownValueReference(other))?,
        };
        if matches!(vr, TORQUE_REQUEST | ENGINE_SPEED) && !value.is_finite() {
            return Err(ModelError::other(format!(
                "input {vr} must be finite, was {value}"
            )));
        }
        if vr == TORQUE_INTERVENTION && !(value.is_finite() && value >= 0.0) {
            return Err(ModelError::other(format!(
                "input torqueIntervention must be finite and >= 0 N.m, was {value}"
            )));
        }
        *slot = value;
        Ok(())
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, ModelError> {
        match vr {
            SEED => Ok(self.params.seed as u32 as i32),
            UNIT_SEED => Ok(self.unit_seed as i32),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32, _log: &Logger) -> Result<(), ModelError> {
        match vr {
            SEED => {
                self.params.seed = u64::from(value as u32);
                Ok(())
            }
            UNIT_SEED => {
                self.unit_seed = value as u32;
                Ok(())
            }
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn do_step(
        &mut self,
        _current_time: f64,
        step: f64,
        _log: &Logger,
    ) -> Result<StepOutcome, ModelError> {
        let inputs = self.inputs;
        self.model
            .as_mut()
            .ok_or_else(|| ModelError::other("fmi2DoStep before initialization"))?
            .do_step(inputs, step)
            .map_err(plant_error)?;
        Ok(StepOutcome::Complete)
    }

    fn reset(&mut self) -> Result<(), ModelError> {
        *self = Self::fresh();
        Ok(())
    }

    fn state(&self) -> Vec<u8> {
        let mut w = Writer::new();
        let mut params = self.params.clone();
        for (vr, ..) in PARAMETERS {
            w.f64(parameter(&mut params, vr).map_or(f64::NAN, |x| *x));
        }
        w.u64(self.params.seed)
            .u32(self.unit_seed)
            .f64(self.inputs.torque_request_nm)
            .f64(self.inputs.engine_speed_rad_s)
            .f64(self.inputs.torque_intervention_nm)
            .f64(self.start_time_s);
        match &self.model {
            Some(model) => {
                let s = model.snapshot();
                w.bool(true)
                    .f64(s.time_s)
                    .f64(s.torque_nm)
                    .f64(s.air_torque_nm)
                    .f64(s.model_air_torque_nm)
                    .f64(s.spark_reduction_nm);
                write_can_state(&mut w, &s.can);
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
        let mut params = EngineEcmParams::default();
        for (vr, ..) in PARAMETERS {
            let value = r.f64("a parameter").map_err(bad)?;
            if let Some(slot) = parameter(&mut params, vr) {
                *slot = value;
            }
        }
        params.seed = r.u64("seed").map_err(bad)?;
        let unit_seed = r.u32("unitSeed").map_err(bad)?;
        let unit = params.for_unit(&UnitVariation::draw(unit_seed));
        let inputs = EngineEcmInputs {
            torque_request_nm: r.f64("torqueRequest").map_err(bad)?,
            engine_speed_rad_s: r.f64("engineSpeed").map_err(bad)?,
            torque_intervention_nm: r.f64("torqueIntervention").map_err(bad)?,
        };
        let start_time_s = r.f64("the start time").map_err(bad)?;
        let model = if r.bool("the model flag").map_err(bad)? {
            let snapshot = EngineEcmSnapshot {
                time_s: r.f64("the time").map_err(bad)?,
                torque_nm: r.f64("the torque").map_err(bad)?,
                air_torque_nm: r.f64("the air-path torque").map_err(bad)?,
                model_air_torque_nm: r.f64("the modeled air-path torque").map_err(bad)?,
                spark_reduction_nm: r.f64("the spark reduction").map_err(bad)?,
                can: read_can_state(&mut r).map_err(bad)?,
            };
            Some(EngineEcm::from_snapshot(unit, &snapshot).map_err(plant_error)?)
        } else {
            None
        };
        r.finish().map_err(bad)?;
        self.params = params;
        self.unit_seed = unit_seed;
        self.inputs = inputs;
        self.start_time_s = start_time_s;
        self.model = model;
        Ok(())
    }
}

/// Writes a CAN signal's state: the last update, the held value, the next frame and its
/// jitter, the jitter stream, the frames in flight.
fn write_can_state(w: &mut Writer, s: &CanState<f64>) {
    let (t0, t, x) = s.last_update.unwrap_or((f64::NAN, f64::NAN, f64::NAN));
    w.bool(s.last_update.is_some()).f64(t0).f64(t).f64(x);
    w.bool(s.held.is_some()).f64(s.held.unwrap_or(f64::NAN));
    w.u64(s.next_frame).f64(s.next_jitter_s);
    w.u64(s.noise.0)
        .bool(s.noise.1.is_some())
        .f64(s.noise.1.unwrap_or(f64::NAN));
    w.u64(s.in_flight.len() as u64);
    for (arrival_s, value) in &s.in_flight {
        w.f64(*arrival_s).f64(*value);
    }
}

/// Reads what [`write_can_state`] wrote.
fn read_can_state(r: &mut Reader<'_>) -> Result<CanState<f64>, String> {
    let updated = r.bool("the CAN update flag")?;
    let (t0, t, x) = (
        r.f64("the CAN start time")?,
        r.f64("the CAN update time")?,
        r.f64("the CAN update value")?,
    );
    let has_held = r.bool("the CAN held flag")?;
    let held = r.f64("the CAN held value")?;
    let next_frame = r.u64("the next CAN frame")?;
    let next_jitter_s = r.f64("the next CAN jitter")?;
    let noise_state = r.u64("the CAN jitter stream")?;
    let has_spare = r.bool("the CAN jitter spare flag")?;
    let spare = r.f64("the CAN jitter spare")?;
    let count = r.u64("the CAN frames in flight")? as usize;
    if count > r.remaining() / 16 {
        return Err(format!("{count} CAN frames in flight do not fit the state"));
    }
    let mut in_flight = Vec::with_capacity(count);
    for _ in 0..count {
        in_flight.push((r.f64("a CAN frame time")?, r.f64("a CAN frame value")?));
    }
    Ok(CanState {
        last_update: updated.then_some((t0, t, x)),
        held: has_held.then_some(held),
        next_frame,
        next_jitter_s,
        noise: (noise_state, has_spare.then_some(spare)),
        in_flight,
    })
}

export_fmi2!(EngineEcmFmu);
