//! `DriverScenario.fmu`: the built-in driver scenarios of [`crankcheck_plant::driver`] as an
//! FMI 2.0 Co-Simulation FMU.
//!
//! Integer parameter `scenario` (1: the thesis test, 2: coast-down only; see the module docs
//! of `crankcheck_plant::driver` for the timelines); outputs `torqueRequest`, `gearRequest`,
//! `lockupCommand` at the current time, measured from the experiment's start time. No inputs.

pub mod variables;

use crankcheck_fmi2_export::{
    InstantiateContext, Logger, Model, ModelError, Reader, StepOutcome, Variable, Warnings, Writer,
    export_fmi2,
};
use crankcheck_plant::PlantError;
use crankcheck_plant::driver::{DriverCommands, Scenario};
pub use variables::{GEAR_REQUEST, LOCKUP_COMMAND, SCENARIO, TORQUE_REQUEST};

/// The GUID of modelDescription/DriverScenario.xml.
pub const GUID: &str = "{e7a4b2c9-6d13-4f80-b5e2-9c3a1f7d0e58}";

/// The DriverScenario FMU instance.
#[derive(Debug)]
pub struct DriverScenarioFmu {
    number: i32,
    start_time_s: f64,
    time_s: f64,
    /// The commands of the last query and the (scenario, time) they are for: the outputs of
    /// one communication point are read by up to three calls.
    cached: Option<(i32, f64, DriverCommands)>,
    /// The scenario of `number` once built, and the phase of the last commands (where the
    /// next phase search starts; no result depends on it).
    built: Option<(i32, Scenario)>,
    phase_hint: usize,
}

fn scenario(number: i32) -> Result<Scenario, ModelError> {
    Scenario::new(number).map_err(|e| match e {
        PlantError::Parameter {
            name,
            expected,
            actual,
        } => ModelError::parameter(name, format!("expected {expected}, got {actual}")),
        other => ModelError::other(other.to_string()),
    })
}

impl DriverScenarioFmu {
    fn fresh(number: i32, start_time_s: f64, time_s: f64) -> Self {
        Self {
            number,
            start_time_s,
            time_s,
            cached: None,
            built: None,
            phase_hint: 0,
        }
    }

    fn commands(&mut self) -> Result<DriverCommands, ModelError> {
        if let Some((number, time_s, commands)) = self.cached
            && number == self.number
            && time_s.to_bits() == self.time_s.to_bits()
        {
            return Ok(commands);
        }
        let built = match self.built {
            Some((number, built)) if number == self.number => built,
            _ => {
                let built = scenario(self.number)?;
                self.built = Some((self.number, built));
                built
            }
        };
        let commands = built.commands_near(self.time_s - self.start_time_s, &mut self.phase_hint);
        self.cached = Some((self.number, self.time_s, commands));
        Ok(commands)
    }
}

impl Model for DriverScenarioFmu {
    const MODEL_IDENTIFIER: &'static str = "DriverScenario";
    const GUID: &'static str = GUID;

    fn variables() -> Vec<Variable> {
        variables::table()
    }

    fn instantiate(_context: &InstantiateContext<'_>, _log: &Logger) -> Result<Self, ModelError> {
        Ok(Self::fresh(1, 0.0, 0.0))
    }

    fn setup_experiment(
        &mut self,
        start_time: f64,
        _stop_time: Option<f64>,
        _tolerance: Option<f64>,
    ) -> Result<(), ModelError> {
        self.start_time_s = start_time;
        self.time_s = start_time;
        self.cached = None;
        Ok(())
    }

    fn exit_initialization_mode(&mut self, _log: &Logger) -> Result<Warnings, ModelError> {
        scenario(self.number)?;
        Ok(Vec::new())
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError> {
        match vr {
            TORQUE_REQUEST => Ok(self.commands()?.torque_request_nm),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, ModelError> {
        match vr {
            SCENARIO => Ok(self.number),
            GEAR_REQUEST => Ok(self.commands()?.gear_request),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32, _log: &Logger) -> Result<(), ModelError> {
        match vr {
            SCENARIO => {
                self.number = value;
                Ok(())
            }
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, ModelError> {
        match vr {
            LOCKUP_COMMAND => Ok(self.commands()?.lockup_command),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn do_step(
        &mut self,
        current_time: f64,
        step: f64,
        _log: &Logger,
    ) -> Result<StepOutcome, ModelError> {
        self.time_s = current_time + step;
        Ok(StepOutcome::Complete)
    }

    fn reset(&mut self) -> Result<(), ModelError> {
        *self = Self::fresh(1, 0.0, 0.0);
        Ok(())
    }

    fn state(&self) -> Vec<u8> {
        let mut w = Writer::new();
        w.u32(self.number as u32)
            .f64(self.start_time_s)
            .f64(self.time_s);
        w.finish()
    }

    fn set_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        let mut r = Reader::new(bytes);
        let number = r.u32("scenario").map_err(ModelError::Other)? as i32;
        let start_time_s = r.f64("the start time").map_err(ModelError::Other)?;
        let time_s = r.f64("the time").map_err(ModelError::Other)?;
        r.finish().map_err(ModelError::Other)?;
        *self = Self::fresh(number, start_time_s, time_s);
        Ok(())
    }
}

export_fmi2!(DriverScenarioFmu);
