//! `CrankshaftTorqueDVM.fmu`: the causal compensation chain
//! ([`crankcheck::chain::CausalChain`]) as an FMI 2.0 Co-Simulation FMU (spec §5).
//!
//! A thin adapter: the variable table is in [`variables`], the FMI side in
//! `crankcheck_fmi2_export`. Timing (spec §5): after the inputs of communication point `t_k`
//! are set, `fmi2GetReal` returns the chain's outputs for sample `k` (evaluated lazily,
//! cached until an input is set); `fmi2DoStep(t_k, h)` commits sample `k`. Until the
//! importer sets an input again, the outputs stay those of sample `k`: an importer that
//! reads right after `fmi2DoStep` (as `fmpy.simulate_fmu` does) records `y_k` at `t_(k+1)`,
//! the causal chain's output series one sample late. (Internally sample `k` enters the
//! chain's memories when the next input is set or the next step begins, so that its
//! outputs can be shown until then; the FMU state records it.)
//!
//! Parameters are fixed: they are set before `fmi2ExitInitializationMode`, which validates
//! them (a bad one is named in the error) and reads the four tables from `resources/`.

pub mod variables;

use crankcheck::chain::{
    CausalChain, ChainError, ChainOutputs, FLAG_OUTPUT_COUNT, REAL_OUTPUT_COUNT, RawSample, Tables,
};
use crankcheck::params::ChainParameters;
use crankcheck::table::csv::{parse_converter, parse_loss_map, parse_residual};
use crankcheck_fmi2_export::{
    InstantiateContext, Logger, Model, ModelError, Reader, StepOutcome, Variable, Warnings, Writer,
    export_fmi2,
};
use std::path::{Path, PathBuf};
use variables as v;

/// The GUID of modelDescription/CrankshaftTorqueDVM.xml.
pub const GUID: &str = "{8c4e8f3e-5b7a-4d2f-9a61-3c2d7e1f0b41}";

/// The integer and boolean parameters as set (validated only on exit from initialization).
#[derive(Debug, Clone, PartialEq)]
struct Settings {
    params: ChainParameters,
    filter_order: i32,
    max_iterations: i32,
    tables: [String; 4],
}

impl Settings {
    fn new() -> Self {
        let params = ChainParameters::default();
        Self {
            filter_order: params.filter.order as i32,
            max_iterations: params.loss_iteration.max_iterations as i32,
            params,
            tables: v::TABLE_FILES.map(str::to_owned),
        }
    }

    /// The parameter set the chain runs with; integer parameters out of range are named.
    fn chain_parameters(&self) -> Result<ChainParameters, ModelError> {
        let mut params = self.params.clone();
        params.filter.order = usize::try_from(self.filter_order)
            .ok()
            .filter(|o| *o >= 1)
            .ok_or_else(|| {
                ModelError::parameter(
                    "filter.order",
                    format!("expected an integer >= 1, was {}", self.filter_order),
                )
            })?;
        params.loss_iteration.max_iterations = u32::try_from(self.max_iterations)
            .ok()
            .filter(|n| *n >= 1)
            .ok_or_else(|| {
                ModelError::parameter(
                    "lossIteration.maxIterations",
                    format!("expected an integer >= 1, was {}", self.max_iterations),
                )
            })?;
        params
            .validate()
            .map_err(|e| ModelError::parameter(e.name.clone(), e.to_string()))?;
        Ok(params)
    }
}

/// The current input values (as set; non-finite values are passed to the chain, which
/// holds the last valid one).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Inputs {
    reals: [f64; 7],
    gear: i32,
    lockup_closed: bool,
}

impl Inputs {
    fn start() -> Self {
        Self {
            reals: v::REAL_INPUT_STARTS,
            gear: v::GEAR_START,
            lockup_closed: v::LOCKUP_START,
        }
    }

    fn sample(&self, time_s: f64) -> RawSample {
        let r = self.reals;
        RawSample {
            time_s,
            wheel_torque_left_nm: r[0],
            wheel_torque_right_nm: r[1],
            engine_speed_rad_s: r[2],
            turbine_speed_rad_s: r[3],
            gearbox_output_speed_rad_s: r[4],
            gear: self.gear,
            oil_temperature_k: r[5],
            lockup_closed: self.lockup_closed,
            reference_torque_nm: r[6],
        }
    }
}

/// The outputs on show, in value-reference order: the Reals `crankshaftTorque` …
/// `relativeDeviation` (100–113), the flags `withinTolerance` … `inputValid` (114–117) and
/// `gearboxLossIterations` (118), taken from one evaluation of the chain.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shown {
    reals: [f64; REAL_OUTPUT_COUNT],
    flags: [bool; FLAG_OUTPUT_COUNT],
    iterations: i32,
}

impl Shown {
    fn new(outputs: &ChainOutputs) -> Self {
        Self {
            reals: outputs.real_outputs(),
            flags: outputs.flag_outputs(),
            iterations: i32::try_from(outputs.stages.gearbox_loss_iterations).unwrap_or(i32::MAX),
        }
    }

    fn real(&self, vr: u32) -> Option<f64> {
        self.reals
            .get(vr.checked_sub(v::CRANKSHAFT_TORQUE)? as usize)
            .copied()
    }

    fn flag(&self, vr: u32) -> Option<bool> {
        self.flags
            .get(vr.checked_sub(v::WITHIN_TOLERANCE)? as usize)
            .copied()
    }
}

/// The communication points the importer steps through, to predict the next one.
///
/// Importers compute the next point either on a grid, `t₀ + n·h` (fmpy, `crankcheck cosim`),
/// or as the sum `t + h`; the two differ in the last bit on some steps. The outputs read
/// before `fmi2DoStep(t, h)` are those of a sample at the predicted `t`; if the importer then
/// passes another `t`, the sample is evaluated again at that `t` (the memories see exactly the
/// importer's times either way). The clock predicts with the form that matched last.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Clock {
    /// The first point of the current run of equal steps, the step [s] and the steps since.
    origin_s: f64,
    step_s: f64,
    steps: u64,
    /// The importer's points were last on the grid and not the sum (the sum at first; kept
    /// while both or neither match).
    on_grid: bool,
    /// The last predictions: on the grid, and the sum.
    grid_next_s: f64,
    sum_next_s: f64,
}

impl Clock {
    /// After `fmi2DoStep(current_s, step_s)`: the predicted next communication point.
    fn advance(&mut self, current_s: f64, step_s: f64) -> f64 {
        let on_grid = current_s.to_bits() == self.grid_next_s.to_bits();
        let on_sum = current_s.to_bits() == self.sum_next_s.to_bits();
        if self.steps > 0 && on_grid != on_sum {
            self.on_grid = on_grid;
        }
        // The same step, up to the rounding of an importer's `t₀+(n+1)·h − (t₀+n·h)`.
        let same_step = (step_s - self.step_s).abs() <= 8.0 * f64::EPSILON * current_s.abs();
        let continues = self.steps > 0 && on_grid && same_step;
        if !continues {
            self.origin_s = current_s;
            self.step_s = step_s;
            self.steps = 0;
        }
        self.steps += 1;
        // `steps` counts communication steps; far below 2⁵³, so exact as f64.
        self.grid_next_s = self.origin_s + self.steps as f64 * self.step_s;
        self.sum_next_s = current_s + step_s;
        if self.on_grid {
            self.grid_next_s
        } else {
            self.sum_next_s
        }
    }
}

/// One instance of the FMU.
pub struct Dvm {
    resources: Option<PathBuf>,
    settings: Settings,
    inputs: Inputs,
    /// Time of the next sample [s]: the communication point reached, as the importer is
    /// expected to pass it to the next `fmi2DoStep` ([`Clock`]).
    time_s: f64,
    /// A sample stepped over by `fmi2DoStep` but not yet in the chain's memories: its time
    /// and inputs. Its outputs are shown until an input is set or the next step begins.
    stepped: Option<(f64, Inputs)>,
    /// The chain's uncommitted evaluation is the `stepped` sample (false after a restore).
    stepped_is_pending: bool,
    /// Built on first use in initialization mode or at its exit, from `settings`.
    chain: Option<CausalChain>,
    /// The tables last parsed and the files they came from: a rebuild with the same files
    /// (initialization mode, then its exit) parses them once.
    parsed_tables: Option<([String; 4], Tables)>,
    /// Outputs of the pending sample, while no input changed.
    cached: Option<Shown>,
    /// How the importer advances its communication points, to take the next sample at the
    /// time it will pass to `fmi2DoStep`.
    clock: Clock,
    /// The communication step size (bits) last checked against the filter cutoff.
    step_checked: Option<u64>,
    /// A non-finite input has been reported to the log.
    non_finite_logged: bool,
}

fn read_table(resources: Option<&Path>, parameter: &str, file: &str) -> Result<String, ModelError> {
    let Some(dir) = resources else {
        return Err(ModelError::parameter(
            parameter,
            format!("cannot read \"{file}\": the importer passed no resource location"),
        ));
    };
    let path = dir.join(file);
    read_bounded(&path).map_err(|e| {
        ModelError::parameter(parameter, format!("cannot read {}: {e}", path.display()))
    })
}

/// The largest table file read [bytes]; the demo vehicle's loss maps are about 250 kB.
const MAX_TABLE_BYTES: u64 = 16 * 1024 * 1024;

/// Reads a regular file of at most [`MAX_TABLE_BYTES`] as UTF-8 text. A table name comes from a
/// parameter or a restored FMU state, so it may name a device or a pipe (`/dev/zero`), whose
/// unbounded read would exhaust memory.
fn read_bounded(path: &Path) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind, Read as _};
    let file = std::fs::File::open(path)?;
    if !file.metadata()?.is_file() {
        return Err(Error::new(ErrorKind::InvalidInput, "not a regular file"));
    }
    let mut text = String::new();
    file.take(MAX_TABLE_BYTES + 1).read_to_string(&mut text)?;
    if text.len() as u64 > MAX_TABLE_BYTES {
        return Err(Error::new(
            ErrorKind::InvalidData,
            format!("larger than the limit of {MAX_TABLE_BYTES} bytes"),
        ));
    }
    Ok(text)
}

fn load_tables(resources: Option<&Path>, files: &[String; 4]) -> Result<Tables, ModelError> {
    let texts: Vec<(String, String)> = files
        .iter()
        .zip(v::TABLE_NAMES)
        .map(|(file, name)| read_table(resources, name, file).map(|t| (file.clone(), t)))
        .collect::<Result<_, _>>()?;
    let named = |i: usize, e: &dyn std::fmt::Display| {
        ModelError::parameter(v::TABLE_NAMES[i], e.to_string())
    };
    Ok(Tables {
        gearbox_loss: parse_loss_map(&texts[0].0, &texts[0].1).map_err(|e| named(0, &e))?,
        oil_pump_loss: parse_loss_map(&texts[1].0, &texts[1].1).map_err(|e| named(1, &e))?,
        converter: parse_converter(&texts[2].0, &texts[2].1).map_err(|e| named(2, &e))?,
        residual: parse_residual(&texts[3].0, &texts[3].1).map_err(|e| named(3, &e))?,
    })
}

fn chain_error(error: ChainError) -> ModelError {
    match error {
        ChainError::Parameter(p) => ModelError::parameter(p.name.clone(), p.to_string()),
        other => ModelError::other(other.to_string()),
    }
}

impl Dvm {
    fn fresh(resources: Option<PathBuf>) -> Self {
        Self {
            resources,
            settings: Settings::new(),
            inputs: Inputs::start(),
            time_s: 0.0,
            stepped: None,
            stepped_is_pending: false,
            chain: None,
            parsed_tables: None,
            cached: None,
            clock: Clock::default(),
            step_checked: None,
            non_finite_logged: false,
        }
    }

    fn build_chain(&mut self) -> Result<CausalChain, ModelError> {
        let params = self.settings.chain_parameters()?;
        let tables = match &self.parsed_tables {
            Some((files, tables)) if *files == self.settings.tables => tables.clone(),
            _ => {
                let tables = load_tables(self.resources.as_deref(), &self.settings.tables)?;
                self.parsed_tables = Some((self.settings.tables.clone(), tables.clone()));
                tables
            }
        };
        CausalChain::new(params, tables).map_err(chain_error)
    }

    fn chain(&mut self) -> Result<&mut CausalChain, ModelError> {
        if self.chain.is_none() {
            self.chain = Some(self.build_chain()?);
        }
        self.chain
            .as_mut()
            .ok_or_else(|| ModelError::other("the chain is not built"))
    }

    /// The outputs shown now: of the stepped sample, else of the sample at `time_s` with
    /// the current inputs. Evaluated once, then served by reference from the cache, so the
    /// many `fmi2Get*` calls of one step read the same outputs without copying them.
    #[inline]
    fn outputs(&mut self) -> Result<&Shown, ModelError> {
        if self.cached.is_none() {
            return self.evaluate();
        }
        self.cached
            .as_ref()
            .ok_or_else(|| ModelError::other("the outputs are not evaluated"))
    }

    /// Evaluates the sample on show ([`Dvm::outputs`]) and caches its outputs.
    #[inline(never)]
    fn evaluate(&mut self) -> Result<&Shown, ModelError> {
        let sample = match self.stepped {
            Some((time_s, inputs)) => inputs.sample(time_s),
            None => self.inputs.sample(self.time_s),
        };
        let outputs = self.chain()?.evaluate(&sample).map_err(chain_error)?;
        self.stepped_is_pending = self.stepped.is_some();
        Ok(self.cached.insert(Shown::new(&outputs)))
    }

    /// Commits the stepped sample, if any, to the chain's memories.
    #[inline]
    fn settle(&mut self) -> Result<(), ModelError> {
        if self.stepped.is_none() {
            return Ok(());
        }
        self.commit_stepped()
    }

    #[inline(never)]
    fn commit_stepped(&mut self) -> Result<(), ModelError> {
        let Some((time_s, inputs)) = self.stepped else {
            return Ok(());
        };
        let pending = self.stepped_is_pending;
        let chain = self.chain()?;
        if !pending {
            chain
                .evaluate(&inputs.sample(time_s))
                .map_err(chain_error)?;
        }
        chain.commit().map_err(chain_error)?;
        self.stepped = None;
        self.stepped_is_pending = false;
        self.cached = None;
        Ok(())
    }

    /// Before an input changes: the stepped sample goes into the memories.
    fn input_set(&mut self) -> Result<(), ModelError> {
        self.settle()?;
        self.cached = None;
        Ok(())
    }

    /// The value of a Real input or parameter; `None` for any other reference.
    fn real_input_or_parameter(&mut self, vr: u32) -> Option<f64> {
        if let Some(i) = real_input_index(vr) {
            return Some(self.inputs.reals[i]);
        }
        v::real_parameter(&mut self.settings.params, vr).map(|value| *value)
    }

    fn parameter_changed(&mut self) {
        self.chain = None;
        self.cached = None;
        self.step_checked = None;
    }
}

impl Model for Dvm {
    const MODEL_IDENTIFIER: &'static str = "CrankshaftTorqueDVM";
    const GUID: &'static str = GUID;

    fn variables() -> Vec<Variable> {
        v::table()
    }

    fn instantiate(context: &InstantiateContext<'_>, _log: &Logger) -> Result<Self, ModelError> {
        Ok(Self::fresh(context.resources.map(Path::to_path_buf)))
    }

    fn setup_experiment(
        &mut self,
        start: f64,
        _stop: Option<f64>,
        _tol: Option<f64>,
    ) -> Result<(), ModelError> {
        self.time_s = start;
        self.cached = None;
        Ok(())
    }

    fn exit_initialization_mode(&mut self, log: &Logger) -> Result<Warnings, ModelError> {
        // Rebuild from the final parameter values; the tables are read here.
        self.chain = Some(self.build_chain()?);
        self.cached = None;
        log.info(&format!(
            "chain ready: filter order {}, cutoff {} Hz",
            self.settings.filter_order, self.settings.params.filter.cutoff_hz
        ));
        Ok(Vec::new())
    }

    fn get_real(&mut self, vr: u32) -> Result<f64, ModelError> {
        if let Some(value) = self.real_input_or_parameter(vr) {
            return Ok(value);
        }
        self.outputs()?
            .real(vr)
            .ok_or(ModelError::UnknownValueReference(vr))
    }

    /// One evaluation (or none, if no output is asked for) serves every output of the call.
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), ModelError> {
        // A run of consecutive output references (an importer reading every output) is
        // one copy.
        if let Some(run) = consecutive(vrs, v::CRANKSHAFT_TORQUE, REAL_OUTPUT_COUNT) {
            values.copy_from_slice(&self.outputs()?.reals[run]);
            return Ok(());
        }
        // The outputs are copied out once: the loop then reads a local copy.
        let shown = if vrs.iter().any(|vr| is_real_output(*vr)) {
            Some(*self.outputs()?)
        } else {
            None
        };
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = match shown.as_ref().and_then(|s| s.real(*vr)) {
                Some(x) => x,
                None => self.get_real(*vr)?,
            };
        }
        Ok(())
    }

    /// The stepped sample is settled once for all the inputs of the call.
    fn set_reals(&mut self, vrs: &[u32], values: &[f64], log: &Logger) -> Result<(), ModelError> {
        // Setting an input first settles the stepped sample (`set_real`); then every finite
        // input is stored, as `set_real` would, until something else comes.
        if vrs
            .first()
            .is_some_and(|vr| real_input_index(*vr).is_some())
        {
            self.input_set()?;
        }
        let mut stored = 0;
        if self.stepped.is_none() {
            for (vr, value) in vrs.iter().zip(values) {
                match real_input_index(*vr) {
                    Some(i) if value.is_finite() => self.inputs.reals[i] = *value,
                    _ => break,
                }
                stored += 1;
            }
        }
        for (vr, value) in vrs.iter().zip(values).skip(stored) {
            self.set_real(*vr, *value, log)?;
        }
        Ok(())
    }

    fn set_real(&mut self, vr: u32, value: f64, log: &Logger) -> Result<(), ModelError> {
        if let Some(i) = real_input_index(vr) {
            if !value.is_finite() && !self.non_finite_logged {
                self.non_finite_logged = true;
                log.warning(&format!(
                    "input value reference {vr} = {value} is not finite: the last valid value is \
                     held and inputValid is false (reported once per instance)"
                ));
            }
            self.input_set()?;
            self.inputs.reals[i] = value;
            return Ok(());
        }
        match v::real_parameter(&mut self.settings.params, vr) {
            Some(slot) => {
                *slot = value;
                self.parameter_changed();
                Ok(())
            }
            None => Err(ModelError::UnknownValueReference(vr)),
        }
    }

    fn get_integer(&mut self, vr: u32) -> Result<i32, ModelError> {
        match vr {
            v::GEAR => Ok(self.inputs.gear),
            v::FILTER_ORDER => Ok(self.settings.filter_order),
            v::LOSS_MAX_ITERATIONS => Ok(self.settings.max_iterations),
            v::GATE_GEAR => Ok(self.settings.params.gate.gear),
            v::GEARBOX_LOSS_ITERATIONS => Ok(self.outputs()?.iterations),
            _ => Err(ModelError::UnknownValueReference(vr)),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32, _log: &Logger) -> Result<(), ModelError> {
        match vr {
            v::GEAR => {
                self.input_set()?;
                self.inputs.gear = value;
                return Ok(());
            }
            v::FILTER_ORDER => self.settings.filter_order = value,
            v::LOSS_MAX_ITERATIONS => self.settings.max_iterations = value,
            v::GATE_GEAR => self.settings.params.gate.gear = value,
            _ => return Err(ModelError::UnknownValueReference(vr)),
        }
        self.parameter_changed();
        Ok(())
    }

    /// One evaluation (or none) serves every boolean output of the call.
    fn get_booleans(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), ModelError> {
        if let Some(run) = consecutive(vrs, v::WITHIN_TOLERANCE, FLAG_OUTPUT_COUNT) {
            values.copy_from_slice(&self.outputs()?.flags[run]);
            return Ok(());
        }
        let shown = if vrs.iter().any(|vr| is_flag_output(*vr)) {
            Some(*self.outputs()?)
        } else {
            None
        };
        for (vr, value) in vrs.iter().zip(values.iter_mut()) {
            *value = match shown.as_ref().and_then(|s| s.flag(*vr)) {
                Some(x) => x,
                None => self.get_boolean(*vr)?,
            };
        }
        Ok(())
    }

    fn get_boolean(&mut self, vr: u32) -> Result<bool, ModelError> {
        let p = &self.settings.params;
        match vr {
            v::LOCKUP_CLOSED => return Ok(self.inputs.lockup_closed),
            v::COMPENSATE_ENGINE_INERTIA => return Ok(p.compensate_engine_inertia),
            v::COMPENSATE_RESIDUAL_LOSS => return Ok(p.compensate_residual_loss),
            _ => {}
        }
        self.outputs()?
            .flag(vr)
            .ok_or(ModelError::UnknownValueReference(vr))
    }

    fn set_boolean(&mut self, vr: u32, value: bool, _log: &Logger) -> Result<(), ModelError> {
        if vr == v::LOCKUP_CLOSED {
            self.input_set()?;
            self.inputs.lockup_closed = value;
            return Ok(());
        }
        let p = &mut self.settings.params;
        match vr {
            v::COMPENSATE_ENGINE_INERTIA => p.compensate_engine_inertia = value,
            v::COMPENSATE_RESIDUAL_LOSS => p.compensate_residual_loss = value,
            _ => return Err(ModelError::UnknownValueReference(vr)),
        }
        self.parameter_changed();
        Ok(())
    }

    fn get_string(&mut self, vr: u32) -> Result<String, ModelError> {
        table_index(vr)
            .map(|i| self.settings.tables[i].clone())
            .ok_or(ModelError::UnknownValueReference(vr))
    }

    fn set_string(&mut self, vr: u32, value: &str, _log: &Logger) -> Result<(), ModelError> {
        let i = table_index(vr).ok_or(ModelError::UnknownValueReference(vr))?;
        self.settings.tables[i] = value.to_owned();
        self.parameter_changed();
        Ok(())
    }

    fn do_step(
        &mut self,
        current_time: f64,
        step: f64,
        _log: &Logger,
    ) -> Result<StepOutcome, ModelError> {
        // A sample stepped over before, with no input set since, goes into the memories
        // now; this step's sample then has the held inputs.
        self.settle()?;
        // The layer checked `current_time` against the time reached (equal up to rounding);
        // the sample is taken at the importer's time, so the memories see its exact grid.
        if self.time_s.to_bits() != current_time.to_bits() {
            self.time_s = current_time;
            self.cached = None;
        }
        // The next sample's filter is designed for this step: a cutoff at or above its
        // Nyquist frequency is refused now, naming filter.cutoffFrequency (checked once per
        // step size while the parameters stay).
        if self.step_checked != Some(step.to_bits()) {
            self.chain()?
                .params()
                .validate_step(step)
                .map_err(|e| ModelError::parameter(e.name.clone(), e.to_string()))?;
            self.step_checked = Some(step.to_bits());
        }
        self.outputs()?;
        // Sample k is stepped over; its outputs stay visible (the cache) until an input is set.
        self.stepped = Some((self.time_s, self.inputs));
        self.stepped_is_pending = true;
        self.time_s = self.clock.advance(current_time, step);
        Ok(StepOutcome::Complete)
    }

    fn reset(&mut self) -> Result<(), ModelError> {
        *self = Self::fresh(self.resources.take());
        Ok(())
    }

    fn state(&self) -> Vec<u8> {
        let mut w = Writer::new();
        let mut params = self.settings.params.clone();
        for vr in v::real_parameter_references() {
            w.f64(v::real_parameter(&mut params, vr).map_or(f64::NAN, |x| *x));
        }
        let p = &self.settings.params;
        w.u32(self.settings.filter_order as u32)
            .u32(self.settings.max_iterations as u32)
            .u32(p.gate.gear as u32)
            .bool(p.compensate_engine_inertia)
            .bool(p.compensate_residual_loss);
        for table in &self.settings.tables {
            w.bytes(table.as_bytes());
        }
        let inputs = |w: &mut Writer, inputs: &Inputs| {
            for x in inputs.reals {
                w.f64(x);
            }
            w.u32(inputs.gear as u32).bool(inputs.lockup_closed);
        };
        inputs(&mut w, &self.inputs);
        w.f64(self.time_s).bool(self.non_finite_logged);
        let c = &self.clock;
        w.f64(c.origin_s)
            .f64(c.step_s)
            .u64(c.steps)
            .bool(c.on_grid)
            .f64(c.grid_next_s)
            .f64(c.sum_next_s);
        match &self.stepped {
            Some((time_s, stepped)) => {
                w.bool(true).f64(*time_s);
                inputs(&mut w, stepped);
            }
            None => {
                w.bool(false);
            }
        }
        match &self.chain {
            Some(chain) => {
                w.bool(true);
                w.bytes(&chain.state_bytes());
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
        let mut settings = Settings::new();
        for vr in v::real_parameter_references() {
            let value = r.f64("a real parameter").map_err(bad)?;
            if let Some(slot) = v::real_parameter(&mut settings.params, vr) {
                *slot = value;
            }
        }
        settings.filter_order = r.u32("filter.order").map_err(bad)? as i32;
        settings.max_iterations = r.u32("lossIteration.maxIterations").map_err(bad)? as i32;
        settings.params.gate.gear = r.u32("gate.gear").map_err(bad)? as i32;
        settings.params.compensate_engine_inertia =
            r.bool("compensateEngineInertia").map_err(bad)?;
        settings.params.compensate_residual_loss = r.bool("compensateResidualLoss").map_err(bad)?;
        for table in &mut settings.tables {
            let len = r.u64("a table name length").map_err(bad)? as usize;
            let text = r.take(len, "a table name").map_err(bad)?;
            *table = String::from_utf8(text.to_vec())
                .map_err(|_| bad("a table name is not UTF-8".into()))?;
        }
        let read_inputs = |r: &mut Reader<'_>| -> Result<Inputs, ModelError> {
            let mut inputs = Inputs::start();
            for x in &mut inputs.reals {
                *x = r.f64("an input").map_err(bad)?;
            }
            inputs.gear = r.u32("gear").map_err(bad)? as i32;
            inputs.lockup_closed = r.bool("lockupClosed").map_err(bad)?;
            Ok(inputs)
        };
        let inputs = read_inputs(&mut r)?;
        let time_s = r.f64("the time").map_err(bad)?;
        let non_finite_logged = r.bool("the log flag").map_err(bad)?;
        let clock = Clock {
            origin_s: r.f64("the clock's origin").map_err(bad)?,
            step_s: r.f64("the clock's step").map_err(bad)?,
            steps: r.u64("the clock's steps").map_err(bad)?,
            on_grid: r.bool("the clock's form").map_err(bad)?,
            grid_next_s: r.f64("the clock's grid point").map_err(bad)?,
            sum_next_s: r.f64("the clock's sum").map_err(bad)?,
        };
        let stepped = if r.bool("the stepped flag").map_err(bad)? {
            let time_s = r.f64("the stepped time").map_err(bad)?;
            Some((time_s, read_inputs(&mut r)?))
        } else {
            None
        };
        let chain_bytes = if r.bool("the chain flag").map_err(bad)? {
            let len = r.u64("the chain state length").map_err(bad)? as usize;
            Some(r.take(len, "the chain state").map_err(bad)?)
        } else {
            None
        };
        r.finish().map_err(bad)?;
        // Rebuild the chain only when the parameters differ from the running one.
        let same_settings = settings == self.settings && self.chain.is_some();
        self.settings = settings;
        self.inputs = inputs;
        self.time_s = time_s;
        self.non_finite_logged = non_finite_logged;
        self.stepped = stepped;
        self.stepped_is_pending = false;
        self.cached = None;
        self.clock = clock;
        self.step_checked = None;
        match chain_bytes {
            Some(bytes) => {
                if !same_settings {
                    self.chain = Some(self.build_chain()?);
                }
                self.chain()?
                    .set_state_bytes(bytes)
                    .map_err(|e| ModelError::other(e.to_string()))?;
            }
            None => self.chain = None,
        }
        Ok(())
    }
}

/// The indices `first..first + vrs.len()` if `vrs` is a non-empty run of consecutive
/// references within the `count` outputs numbered from `base`.
fn consecutive(vrs: &[u32], base: u32, count: usize) -> Option<std::ops::Range<usize>> {
    let first = vrs.first()?.checked_sub(base)? as usize;
    let end = first.checked_add(vrs.len()).filter(|end| *end <= count)?;
    let in_order = vrs
        .iter()
        .zip(vrs[0]..)
        .all(|(vr, expected)| *vr == expected);
    in_order.then_some(first..end)
}

/// The index in `Inputs::reals` of the Real input `vr` (value references 1–7).
fn real_input_index(vr: u32) -> Option<usize> {
    (v::WHEEL_TORQUE_LEFT..=v::REFERENCE_TORQUE)
        .contains(&vr)
        .then(|| (vr - v::WHEEL_TORQUE_LEFT) as usize)
}

/// Whether `vr` is one of the Real outputs (value references 100–113).
fn is_real_output(vr: u32) -> bool {
    (v::CRANKSHAFT_TORQUE..=v::RELATIVE_DEVIATION).contains(&vr)
}

/// Whether `vr` is one of the Boolean outputs (value references 114–117).
fn is_flag_output(vr: u32) -> bool {
    (v::WITHIN_TOLERANCE..=v::INPUT_VALID).contains(&vr)
}

/// The index of the table parameter `vr` (`tables.*`, 230–233).
fn table_index(vr: u32) -> Option<usize> {
    (v::TABLE_GEARBOX_LOSS..v::TABLE_GEARBOX_LOSS + 4)
        .contains(&vr)
        .then(|| (vr - v::TABLE_GEARBOX_LOSS) as usize)
}

export_fmi2!(Dvm);
