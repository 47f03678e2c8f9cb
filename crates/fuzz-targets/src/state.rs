//! Serialized FMU states of the DVM model: the export layer's format and the model's own bytes.

use crankcheck_fmi2_export::serialize::{SavedState, deserialize, serialize};
use crankcheck_fmi2_export::state_machine::FmiState;
use crankcheck_fmi2_export::{InstantiateContext, Logger, Model};
use crankshaft_torque_dvm::Dvm;
use crankshaft_torque_dvm::variables as v;

use crate::fixtures::dvm_resources;

/// The communication step of the steps taken after a restore [s].
const STEP_S: f64 = 0.01;

/// A fresh DVM instance over the small tables, out of initialization mode.
fn initialized_dvm(log: &Logger) -> Dvm {
    let context = InstantiateContext {
        instance_name: "fuzz",
        resources: Some(dvm_resources()),
        visible: false,
    };
    let mut dvm = Dvm::instantiate(&context, log)
        .unwrap_or_else(|e| panic!("the DVM does not instantiate over valid tables: {e}"));
    dvm.exit_initialization_mode(log)
        .unwrap_or_else(|e| panic!("the DVM refuses its default parameters: {e}"));
    dvm
}

/// Restores `model_bytes` into a fresh initialized instance; if the model accepts them, reads
/// its outputs and takes three steps from `time_s`, as an importer continues after
/// `fmi2SetFMUstate`. Refusals of the state or of a step are fine; panics are not. Returns
/// how many steps completed, or the model's message when it refuses the state.
pub fn restore_and_step(model_bytes: &[u8], time_s: f64) -> Result<usize, String> {
    let log = Logger::memory("fuzz");
    let mut dvm = initialized_dvm(&log);
    dvm.set_state(model_bytes).map_err(|e| e.to_string())?;
    let mut t = time_s;
    for steps in 0..3 {
        let _ = dvm.get_real(v::CRANKSHAFT_TORQUE);
        if dvm.do_step(t, STEP_S, &log).is_err() {
            return Ok(steps);
        }
        t += STEP_S;
    }
    Ok(3)
}

/// The layer's `deserialize` for the DVM; an accepted state's model bytes restored into a
/// fresh instance, which then steps. The bytes are also tried as the model's own state
/// (what `Model::set_state` receives), which a fuzzer reaches more easily without the header.
pub fn fmu_state(data: &[u8]) {
    if let Ok(saved) = deserialize::<Dvm>(data) {
        let _ = restore_and_step(&saved.model, saved.time);
    }
    let _ = restore_and_step(data, 0.0);
}

/// A serialized state of the DVM after thirty steps of a plausible drive: the seed of the
/// `fmu_state` corpus (`cargo run -p crankcheck-fuzz-targets --example write_seeds`).
pub fn dvm_seed_state() -> Vec<u8> {
    let log = Logger::memory("seed");
    let mut dvm = initialized_dvm(&log);
    let mut time_s = 0.0;
    for k in 0..30 {
        let t = f64::from(k) * STEP_S;
        let reals = [
            500.0 + 80.0 * (3.0 * t).sin(),
            -(480.0 + 60.0 * (2.0 * t).cos()),
            200.0 + 30.0 * t,
            199.0 + 30.0 * t,
            (199.0 + 30.0 * t) / 1.95,
            350.0,
            260.0 + 10.0 * t.sin(),
        ];
        for (i, x) in (0u32..).zip(reals) {
            dvm.set_real(v::WHEEL_TORQUE_LEFT + i, x, &log)
                .unwrap_or_else(|e| panic!("input {i} refused: {e}"));
        }
        dvm.do_step(t, STEP_S, &log)
            .unwrap_or_else(|e| panic!("step {k} refused: {e}"));
        time_s = t + STEP_S;
    }
    let saved = SavedState {
        fmi_state: FmiState::StepComplete,
        time: time_s,
        start_time: 0.0,
        model: dvm.state(),
    };
    serialize::<Dvm>(&saved)
}
