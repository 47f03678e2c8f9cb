//! Initialization in the FMI 2.0 order (the steps are listed in the module documentation of
//! [`crate::master`]).

use crankcheck_fmi2_import::Status;

use super::parameters::set_parameters;
use super::resolve::System;
use super::spec::{MasterError, SystemSpec};
use super::stepping::{Located, apply_feeds};

impl System {
    /// Sets up the experiment, sets the parameters, and initializes every component with its
    /// inputs propagated along the connections; returns the worst status of the calls that
    /// produced the outputs of `t0`.
    pub(super) fn initialize(
        &mut self,
        spec: &SystemSpec,
        located: &mut Located<'_>,
        t0: f64,
        stop: f64,
    ) -> Result<Status, MasterError> {
        let init = MasterError::Initialization;
        for c in self.comps.iter_mut() {
            c.instance
                .setup_experiment(None, t0, Some(stop))
                .map_err(init)?;
        }
        set_parameters(&spec.components, &mut self.comps)?;
        for c in self.comps.iter_mut() {
            c.instance.enter_initialization_mode().map_err(init)?;
        }
        // Every output is read once first, so that a source not yet visited (in a cycle) offers
        // its initial value rather than zero.
        for c in self.comps.iter_mut() {
            c.get_outputs().map_err(init)?;
        }
        for &k in &self.order {
            apply_feeds(&mut self.comps, located, k, t0);
            self.comps[k].set_inputs().map_err(init)?;
            self.comps[k].get_outputs().map_err(init)?;
        }
        let mut worst = Status::Ok;
        for c in self.comps.iter_mut() {
            worst = worst.max(c.instance.exit_initialization_mode().map_err(init)?);
        }
        for c in self.comps.iter_mut() {
            worst = worst.max(c.get_outputs().map_err(init)?);
        }
        Ok(worst)
    }
}
