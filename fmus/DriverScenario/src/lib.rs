//! `DriverScenario.fmu`: the driver of [`crankcheck_plant::driver`] as an FMI 2.0
//! Co-Simulation FMU.
//!
//! Integer parameter `scenario` (1–7; see the module docs of `crankcheck_plant::driver`);
//! inputs `vehicleSpeed`, `engineSpeed`, `gear` (from the Driveline); outputs
//! `torqueRequest`, `gearRequest`, `lockupCommand`, `pedal`, `brakeTorque`. The scenario's
//! time counts from the experiment's start time. The outputs are functions of the state:
//! a step from `t` to `t + h` uses the inputs set before it and sets the outputs of `t + h`.

pub mod variables;

use crankcheck_fmi2_export::{
    InstantiateContext, Logger, Model, ModelError, Reader, StepOutcome, Variable, Warnings, Writer,
    export_fmi2,
};
use crankcheck_plant::PlantError;
use crankcheck_plant::driver::{
    Driver, DriverInputs, DriverOutputs, DriverState, START_INPUTS, STATE_VALUES,
};
pub use variables::{
    BRAKE_TORQUE, ENGINE_SPEED, GEAR, GEAR_REQUEST, LOCKUP_COMMAND, PEDAL, SCENARIO,
    TORQUE_REQUEST, VEHICLE_SPEED,
};

/// The GUID of modelDescription/DriverScenario.xml.
pub const GUID: &str = "{e7a4b2c9-6d13-4f80-b5e2-9c3a1f7d0e58}";

/// The DriverScenario FMU instance.
#[derive(Debug)]
pub struct DriverScenarioFmu {
    number: i32,
    start_time_s: f64,
    inputs: DriverInputs,
    /// The driver from the end of initialization on.
    driver: Option<Driver>,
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

impl DriverScenarioFmu {
    fn fresh() -> Self {
        Self {
            number: 1,
            start_time_s: 0.0,
            inputs: START_INPUTS,
            driver: None,
        }
    }

    /// The outputs: the driver's, or before the end of initialization those a driver
    /// started now from the present inputs would have.
    fn outputs(&self) -> Result<DriverOutputs, ModelError> {
        match &self.driver {
            Some(driver) => Ok(driver.outputs()),
            None => Driver::new(self.number, self.inputs)
                .map(|d| d.outputs())
                .map_err(plant_error),
        }
    }
}

impl Model for DriverScenarioFmu {
    const MODEL_IDENTIFIER: &'static str = "DriverScenario";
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
        self.driver = Some(Driver::new(self.number, self.inputs).map_err(plant_error)?);
        Ok(Vec::new())
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError> {
        match vr {
            TORQUE_REQUEST => Ok(self.outputs()?.torque_request_nm),
            PEDAL => Ok(self.outputs()?.pedal),
            BRAKE_TORQUE => Ok(self.outputs()?.brake_torque_nm),
            VEHICLE_SPEED => Ok(self.inputs.vehicle_speed_m_s),
            ENGINE_SPEED => Ok(self.inputs.engine_speed_rad_s),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn set_real(&mut self, vr: u32, value: f64, _log: &Logger) -> Result<(), ModelError> {
        let (slot, name) = match vr {
            VEHICLE_SPEED => (&mut self.inputs.vehicle_speed_m_s, "vehicleSpeed"),
            ENGINE_SPEED => (&mut self.inputs.engine_speed_rad_s, "engineSpeed"),
            other => return Err(ModelError::UnknownValueReference(other)),
        };
        if !value.is_finite() {
            return Err(ModelError::other(format!(
                "input {name} must be finite, was {value}"
            )));
        }
        *slot = value;
        Ok(())
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, ModelError> {
        match vr {
            SCENARIO => Ok(self.number),
            GEAR_REQUEST => Ok(self.outputs()?.gear_request),
            GEAR => Ok(self.inputs.gear),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32, _log: &Logger) -> Result<(), ModelError> {
        match vr {
            SCENARIO => self.number = value,
            GEAR => self.inputs.gear = value,
            other => return Err(ModelError::UnknownValueReference(other)),
        }
        Ok(())
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, ModelError> {
        match vr {
            LOCKUP_COMMAND => Ok(self.outputs()?.lockup_command),
            other => Err(ModelError::UnknownValueReference(other)),
        }
    }

    fn do_step(
        &mut self,
        current_time: f64,
        step: f64,
        _log: &Logger,
    ) -> Result<StepOutcome, ModelError> {
        let inputs = self.inputs;
        let time_s = current_time + step - self.start_time_s;
        self.driver
            .as_mut()
            .ok_or_else(|| ModelError::other("fmi2DoStep before initialization"))?
            .advance_to(time_s, inputs)
            .map_err(plant_error)?;
        Ok(StepOutcome::Complete)
    }

    fn reset(&mut self) -> Result<(), ModelError> {
        *self = Self::fresh();
        Ok(())
    }

    /// The number, the start time, the inputs, then the driver's state if initialized.
    fn state(&self) -> Vec<u8> {
        let mut w = Writer::new();
        w.u32(self.number as u32)
            .f64(self.start_time_s)
            .f64(self.inputs.vehicle_speed_m_s)
            .f64(self.inputs.engine_speed_rad_s)
            .u32(self.inputs.gear as u32);
        match &self.driver {
            Some(driver) => {
                w.bool(true);
                for value in driver.state().to_values() {
                    w.f64(value);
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
        let number = r.u32("scenario").map_err(bad)? as i32;
        let start_time_s = r.f64("the start time").map_err(bad)?;
        let inputs = DriverInputs {
            vehicle_speed_m_s: r.f64("vehicleSpeed").map_err(bad)?,
            engine_speed_rad_s: r.f64("engineSpeed").map_err(bad)?,
            gear: r.u32("gear").map_err(bad)? as i32,
        };
        let driver = if r.bool("the driver flag").map_err(bad)? {
            let mut values = [0.0; STATE_VALUES];
            for value in &mut values {
                *value = r.f64("a driver state value").map_err(bad)?;
            }
            let state = DriverState::from_values(&values).map_err(plant_error)?;
            Some(Driver::from_state(number, state).map_err(plant_error)?)
        } else {
            None
        };
        r.finish().map_err(bad)?;
        *self = Self {
            number,
            start_time_s,
            inputs,
            driver,
        };
        Ok(())
    }
}

export_fmi2!(DriverScenarioFmu);
