//! The co-simulation master: initialization, fixed-step stepping with Jacobi or Gauss–Seidel
//! coupling, CSV recording, clean stop on `fmi2Discard`/`fmi2Error`.
//!
//! # Initialization (FMI 2.0 order)
//! 1. every component: `fmi2Instantiate` (instance name = component name, the model
//!    description's GUID, resource URI `file:///…/resources`), then `fmi2SetupExperiment(t0, stop)`;
//! 2. parameter bindings set (`fmi2Set*`, in binding order, so a later binding of a name wins;
//!    a Real given with a `unit` is converted to the variable's unit, see
//!    [`convert_to_variable_unit`]);
//! 3. every component: `fmi2EnterInitializationMode`;
//! 4. every component's outputs are read once; then in Gauss–Seidel order (below), per
//!    component: its CSV inputs sampled at `t0` and its
//!    connected inputs taken from the (already propagated) outputs of their sources, set, then its
//!    outputs read — so along an acyclic connection graph every input sees its source's initial
//!    value;
//! 5. every component: `fmi2ExitInitializationMode`; outputs read; the row `t0` is recorded.
//!
//! # System connectors
//! An SSD's own input connectors feed the component inputs connected to them (with the
//! connection's linear transformation) from a CSV input column named like the connector, or 0
//! when no input file has one (`fmpy.ssp`'s start value); its output connectors are recorded as
//! columns named like the connector, after the component outputs.
//!
//! # Stepping
//! Communication points `t_n = t0 + n·h` (computed, never summed); the step passed to
//! `fmi2DoStep(t_n, ·)` is `t_{n+1} − t_n` (exactly `fmpy.simulate_fmu`'s choice). The number of
//! steps is the largest `N` with `t0 + N·h ≤ stop` (`math.isclose` tolerance); no shorter last step.
//! - **Jacobi**: every component gets its inputs from the outputs at `t_n` (CSV inputs sampled at
//!   `t_n`), all step, then all outputs are read.
//! - **Gauss–Seidel**: components step one after another in topological order of the connection
//!   graph (source before destination); each takes the newest outputs, i.e. `t_{n+1}` outputs of
//!   components earlier in the order. Ties between ready components go to the one declared first in
//!   the system; in a cycle, the not-yet-ordered component declared first is taken next (its inputs
//!   from later components in the cycle are then one step old).
//!
//! After each step the outputs are read and recorded as the row `t_{n+1}`. A single FMU run
//! therefore gives exactly `fmpy.simulate_fmu`'s samples: the row at `t0` after initialization,
//! the row at `t_{n+1}` after `fmi2DoStep(t_n, h)` with the inputs of `t_n` still set.
//!
//! # Output CSV
//! `time`, then one column per recorded variable `component.variable`, then `status`: the worst
//! `fmi2Status` code of the calls that produced the row (0 OK, 1 Warning). When a call returns
//! `fmi2Discard` or `fmi2Error`, the run stops: the rows so far stay, one last row is written at
//! the communication point the failed step was to reach, with `NaN` in every variable and the
//! status code (2 Discard, 3 Error, 4 Fatal) in `status`; the run reports a non-zero exit.
//! Every cell is a plain number, so the file stays readable by pandas, numpy and fmpy.
//!
//! # Performance
//! Value references and buffers are resolved once; the stepping loop does not allocate; each
//! component gets at most one batched `fmi2Set*`/`fmi2Get*` call per type and step. The loop
//! only copies each row's values; a writer thread formats and writes them (`record`), so the
//! text formatting overlaps the stepping when a second core is free.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crankcheck_fmi2_import::model_description::{
    Causality, ScalarVariable, Variability, VariableType,
};
use crankcheck_fmi2_import::{
    CallError, Fmu, FmuSource, ImportError, Instance, LogRecord, Logger, Status,
};

use crate::input::{InputTable, Interpolation, Position, isclose, locate, value_at};
use crate::record::{Batch, CellKind, Exchange, RowFormatter, RowWidth};
use crate::ssp::{
    Connector, ConnectorKind, ConnectorType, Origin, Parameter, ParameterValue, SystemConnection,
    SystemDescription,
};

/// Coupling algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Algorithm {
    /// All components step from the outputs of the previous communication point.
    Jacobi,
    /// Components step one after another in connection order, each using the newest outputs.
    GaussSeidel,
}

/// Errors that stop a run before it starts (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum MasterError {
    /// Loading or instantiating a component's FMU failed.
    #[error("component \"{component}\": {source}")]
    Import {
        /// Component name.
        component: String,
        /// The cause.
        source: ImportError,
    },
    /// A call during initialization returned `fmi2Discard`/`fmi2Error`/`fmi2Fatal`.
    #[error("initialization: {0}")]
    Initialization(CallError),
    /// A variable named in the system, the input files or `--record` is wrong.
    #[error("{origin}: {message}")]
    Variable {
        /// Where it was named.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// Start, stop or step are unusable.
    #[error("experiment: {0}")]
    Experiment(String),
    /// Writing the output failed.
    #[error("{path}: {source}")]
    Output {
        /// The output file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// One component to run.
#[derive(Debug, Clone)]
pub struct ComponentSpec {
    /// Instance name (column prefix).
    pub name: String,
    /// The `.fmu` file or unpacked folder, or an `.fmu` packed in an `.ssp`.
    pub fmu: FmuSource,
    /// Parameter bindings.
    pub parameters: Vec<Parameter>,
    /// Connectors declared in the system description (checked against the FMU).
    pub connectors: Vec<Connector>,
    /// Where the component was declared (for errors).
    pub origin: Origin,
}

/// A connection `end = factor · start + offset`.
#[derive(Debug, Clone)]
pub struct ConnectionSpec {
    /// Source component.
    pub start_element: String,
    /// Source variable.
    pub start_connector: String,
    /// Destination component.
    pub end_element: String,
    /// Destination variable.
    pub end_connector: String,
    /// Factor.
    pub factor: f64,
    /// Offset.
    pub offset: f64,
    /// Where it was declared (for errors).
    pub origin: String,
}

/// The system to run.
#[derive(Debug, Clone)]
pub struct SystemSpec {
    /// Components in declaration order.
    pub components: Vec<ComponentSpec>,
    /// Connections.
    pub connections: Vec<ConnectionSpec>,
    /// Component inputs fed by the system's own input connectors.
    pub system_inputs: Vec<SystemPortSpec>,
    /// Component outputs shown as the system's own output connectors.
    pub system_outputs: Vec<SystemPortSpec>,
    /// True for a single FMU run: input columns and `--record` may then use plain variable names.
    pub single_fmu: bool,
}

/// A system connector and the component variable it is connected to.
///
/// A system input feeds the component input `factor · value + offset`, its value coming from a CSV
/// input column named like the connector (0 when no file has one, as in `fmpy.ssp`); a system
/// output is recorded as a column named like the connector.
#[derive(Debug, Clone)]
pub struct SystemPortSpec {
    /// The system connector's name.
    pub name: String,
    /// Component.
    pub element: String,
    /// Component variable.
    pub connector: String,
    /// Factor (inputs).
    pub factor: f64,
    /// Offset (inputs).
    pub offset: f64,
    /// Where the connection was declared.
    pub origin: String,
}

impl SystemPortSpec {
    fn from_ssp(c: &SystemConnection) -> Self {
        Self {
            name: c.system_connector.clone(),
            element: c.element.clone(),
            connector: c.connector.clone(),
            factor: c.factor,
            offset: c.offset,
            origin: c.origin.to_string(),
        }
    }
}

impl SystemSpec {
    /// From an SSP system description.
    pub fn from_ssp(ssd: &SystemDescription) -> Self {
        Self {
            components: ssd
                .components
                .iter()
                .map(|c| ComponentSpec {
                    name: c.name.clone(),
                    fmu: c.source.clone(),
                    parameters: c.parameters.clone(),
                    connectors: c.connectors.clone(),
                    origin: c.origin.clone(),
                })
                .collect(),
            connections: ssd
                .connections
                .iter()
                .map(|c| ConnectionSpec {
                    start_element: c.start_element.clone(),
                    start_connector: c.start_connector.clone(),
                    end_element: c.end_element.clone(),
                    end_connector: c.end_connector.clone(),
                    factor: c.factor,
                    offset: c.offset,
                    origin: c.origin.to_string(),
                })
                .collect(),
            system_inputs: ssd
                .system_connections
                .iter()
                .filter(|c| c.direction == ConnectorKind::Input)
                .map(SystemPortSpec::from_ssp)
                .collect(),
            system_outputs: ssd
                .system_connections
                .iter()
                .filter(|c| c.direction == ConnectorKind::Output)
                .map(SystemPortSpec::from_ssp)
                .collect(),
            single_fmu: false,
        }
    }

    /// A single FMU as a system of one component called `name`.
    pub fn single(name: &str, fmu: &Path) -> Self {
        Self {
            components: vec![ComponentSpec {
                name: name.to_string(),
                fmu: FmuSource::Path(fmu.to_path_buf()),
                parameters: Vec::new(),
                connectors: Vec::new(),
                origin: Origin {
                    file: fmu.to_path_buf(),
                    line: 0,
                },
            }],
            connections: Vec::new(),
            system_inputs: Vec::new(),
            system_outputs: Vec::new(),
            single_fmu: true,
        }
    }
}

/// Settings of one run.
#[derive(Clone)]
pub struct RunOptions {
    /// `t0` in s.
    pub start_time: f64,
    /// Stop time in s.
    pub stop_time: f64,
    /// Communication step `h` in s.
    pub step: f64,
    /// Coupling.
    pub algorithm: Algorithm,
    /// Variables to record (`component.variable`); empty: every output of every component.
    pub record: Vec<String>,
    /// Input tables.
    pub inputs: Vec<InputTable>,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Receives the FMUs' log messages (default: stderr, above the progress bar).
    pub logger: Option<Logger>,
}

/// Why and where a run stopped early.
#[derive(Debug, Clone, PartialEq)]
pub struct Stop {
    /// Communication point where the failed step began (the last recorded row).
    pub time: f64,
    /// The failed call.
    pub error: CallError,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    /// Steps completed.
    pub steps: u64,
    /// Steps planned.
    pub planned_steps: u64,
    /// Rows written (without the stop row).
    pub rows: u64,
    /// The early stop, if any.
    pub stop: Option<Stop>,
    /// Wall time of the stepping loop.
    pub loop_time: Duration,
    /// Order in which Gauss–Seidel steps the components (names).
    pub order: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Real,
    Integer,
    Boolean,
}

fn kind_of(v: &ScalarVariable) -> Option<Kind> {
    match v.kind {
        VariableType::Real => Some(Kind::Real),
        VariableType::Integer | VariableType::Enumeration => Some(Kind::Integer),
        VariableType::Boolean => Some(Kind::Boolean),
        VariableType::String => None,
    }
}

/// Value references and values of one direction (inputs or outputs) of a component.
#[derive(Default)]
struct Buffers {
    real_vrs: Vec<u32>,
    real: Vec<f64>,
    int_vrs: Vec<u32>,
    int: Vec<i32>,
    bool_vrs: Vec<u32>,
    boolean: Vec<bool>,
}

fn find_or_push<T: Default>(vrs: &mut Vec<u32>, values: &mut Vec<T>, vr: u32) -> usize {
    if let Some(i) = vrs.iter().position(|&v| v == vr) {
        return i;
    }
    vrs.push(vr);
    values.push(T::default());
    vrs.len() - 1
}

impl Buffers {
    fn slot(&mut self, kind: Kind, vr: u32) -> usize {
        match kind {
            Kind::Real => find_or_push(&mut self.real_vrs, &mut self.real, vr),
            Kind::Integer => find_or_push(&mut self.int_vrs, &mut self.int, vr),
            Kind::Boolean => find_or_push(&mut self.bool_vrs, &mut self.boolean, vr),
        }
    }

    fn get(&self, kind: Kind, i: usize) -> f64 {
        match kind {
            Kind::Real => self.real[i],
            Kind::Integer => f64::from(self.int[i]),
            Kind::Boolean => f64::from(u8::from(self.boolean[i])),
        }
    }

    fn put(&mut self, kind: Kind, i: usize, v: f64) {
        match kind {
            Kind::Real => self.real[i] = v,
            // Integer sources and integral CSV columns only (checked at setup).
            Kind::Integer => self.int[i] = v as i32,
            Kind::Boolean => self.boolean[i] = v != 0.0,
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Link {
    source: usize,
    source_kind: Kind,
    source_slot: usize,
    kind: Kind,
    slot: usize,
    factor: f64,
    offset: f64,
}

#[derive(Debug, Clone, Copy)]
struct CsvFeed {
    table: usize,
    column: usize,
    how: Interpolation,
    kind: Kind,
    slot: usize,
    factor: f64,
    offset: f64,
}

struct Comp {
    name: String,
    // Dropped before `fmu` (field order), so the instance is freed while the library and the
    // unpacked folder still exist.
    instance: Instance,
    fmu: Fmu,
    inputs: Buffers,
    outputs: Buffers,
    links: Vec<Link>,
    feeds: Vec<CsvFeed>,
}

impl Comp {
    fn variable<'a>(&'a self, name: &str, origin: &str) -> Result<&'a ScalarVariable, MasterError> {
        self.fmu
            .model_description()
            .variable(name)
            .ok_or_else(|| MasterError::Variable {
                origin: origin.to_string(),
                message: format!(
                    "component \"{}\" ({}) has no variable \"{name}\"",
                    self.name,
                    self.fmu.source().display()
                ),
            })
    }

    fn set_inputs(&mut self) -> Result<Status, CallError> {
        let mut worst = Status::Ok;
        let b = &self.inputs;
        if !b.real_vrs.is_empty() {
            worst = worst.max(self.instance.set_real(&b.real_vrs, &b.real)?);
        }
        if !b.int_vrs.is_empty() {
            worst = worst.max(self.instance.set_integer(&b.int_vrs, &b.int)?);
        }
        if !b.bool_vrs.is_empty() {
            worst = worst.max(self.instance.set_boolean(&b.bool_vrs, &b.boolean)?);
        }
        Ok(worst)
    }

    fn get_outputs(&mut self) -> Result<Status, CallError> {
        let mut worst = Status::Ok;
        let b = &mut self.outputs;
        if !b.real_vrs.is_empty() {
            worst = worst.max(self.instance.get_real(&b.real_vrs, &mut b.real)?);
        }
        if !b.int_vrs.is_empty() {
            worst = worst.max(self.instance.get_integer(&b.int_vrs, &mut b.int)?);
        }
        if !b.bool_vrs.is_empty() {
            worst = worst.max(self.instance.get_boolean(&b.bool_vrs, &mut b.boolean)?);
        }
        Ok(worst)
    }
}

/// Topological order of `n` components for Gauss–Seidel: `edges` are (source, destination).
///
/// Kahn's algorithm; among ready components the lowest index (declared first) goes first; when
/// only cycles remain, the lowest-index remaining component is taken next. Self-loops are ignored.
pub fn gauss_seidel_order(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
    let mut indegree = vec![0usize; n];
    for &(a, b) in edges {
        if a != b {
            indegree[b] += 1;
        }
    }
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let next = (0..n)
            .find(|&i| !done[i] && indegree[i] == 0)
            .or_else(|| (0..n).find(|&i| !done[i]));
        let Some(i) = next else { break };
        done[i] = true;
        order.push(i);
        for &(a, b) in edges {
            if a == i && a != b && !done[b] {
                indegree[b] = indegree[b].saturating_sub(1);
            }
        }
    }
    order
}

/// Converts a Real parameter value given in `unit` to the unit of `var`, using the FMU's
/// `UnitDefinitions`: a display unit of the variable's unit (`display = factor·value + offset`),
/// or two units with the same SI base-unit exponents (`SI = factor·value + offset`). A value for a
/// variable without a unit attribute is used as it is.
pub fn convert_to_variable_unit(
    md: &crankcheck_fmi2_import::ModelDescription,
    var: &ScalarVariable,
    value: f64,
    unit: &str,
) -> Result<f64, String> {
    let Some(target) = var.unit.as_deref() else {
        return Ok(value);
    };
    if target == unit {
        return Ok(value);
    }
    let find = |name: &str| md.unit_definitions.iter().find(|u| u.name == name);
    if let Some(display) =
        find(target).and_then(|u| u.display_units.iter().find(|d| d.name == unit))
    {
        return Ok((value - display.offset) / display.factor);
    }
    if let (Some(from), Some(to)) = (
        find(unit).and_then(|u| u.base_unit.as_ref()),
        find(target).and_then(|u| u.base_unit.as_ref()),
    ) && from.exponents == to.exponents
    {
        let si = from.factor * value + from.offset;
        return Ok((si - to.offset) / to.factor);
    }
    Err(format!(
        "variable \"{}\" is in {target}; the value {value} is given in {unit}, which the FMU's UnitDefinitions do not convert to {target}",
        var.name
    ))
}

fn settable_value(var: &ScalarVariable, value: &ParameterValue) -> Result<SetValue, String> {
    let name = &var.name;
    match (var.kind, value) {
        (VariableType::Real, ParameterValue::Real(v)) => Ok(SetValue::Real(*v)),
        (VariableType::Real, ParameterValue::Integer(v)) => Ok(SetValue::Real(f64::from(*v))),
        (VariableType::Integer | VariableType::Enumeration, ParameterValue::Integer(v)) => {
            Ok(SetValue::Integer(*v))
        }
        (VariableType::Integer | VariableType::Enumeration, ParameterValue::Real(v))
            if v.fract() == 0.0 && v.abs() <= f64::from(i32::MAX) =>
        {
            Ok(SetValue::Integer(*v as i32))
        }
        (VariableType::Enumeration, ParameterValue::Enumeration(s)) => s
            .trim()
            .parse::<i32>()
            .map(SetValue::Integer)
            .map_err(|_| {
                format!("variable \"{name}\": enumeration literal \"{s}\" — give the literal's integer value")
            }),
        (VariableType::Boolean, ParameterValue::Boolean(b)) => Ok(SetValue::Boolean(*b)),
        (VariableType::String, ParameterValue::String(s)) => Ok(SetValue::String(s.clone())),
        (kind, value) => Err(format!(
            "variable \"{name}\" is {kind:?} but the bound value is {value:?}"
        )),
    }
}

enum SetValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// A record column: component, kind, output slot.
struct Column {
    comp: usize,
    kind: Kind,
    slot: usize,
}

fn csv_escape(name: &str) -> String {
    if name.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", name.replace('"', "\"\""))
    } else {
        name.to_string()
    }
}

/// Writes a real in the shortest form that reads back to the same `f64` (`NaN`, `inf` and
/// `-inf` for non-finite values, which Python, numpy and pandas read); see
/// [`crate::record::push_real`].
fn write_real(out: &mut impl Write, v: f64) -> std::io::Result<()> {
    let mut text = Vec::with_capacity(24);
    crate::record::push_real(&mut text, v);
    out.write_all(&text)
}

/// Finds the component and variable a `component.variable` name means.
fn split_name(comps: &[Comp], name: &str, single: bool) -> Option<(usize, String)> {
    let mut best: Option<(usize, String)> = None;
    for (i, c) in comps.iter().enumerate() {
        if let Some(rest) = name.strip_prefix(&c.name).and_then(|r| r.strip_prefix('.'))
            && best
                .as_ref()
                .is_none_or(|(j, _)| comps[*j].name.len() < c.name.len())
        {
            best = Some((i, rest.to_string()));
        }
    }
    if best.is_none() && single {
        return Some((0, name.to_string()));
    }
    best
}

/// Runs the system and writes the CSV to `out` (`out_path` names it in errors).
pub fn run(
    system: &SystemSpec,
    options: &RunOptions,
    out: &mut (dyn Write + Send),
    out_path: &Path,
) -> Result<RunReport, MasterError> {
    let (t0, stop, h) = (options.start_time, options.stop_time, options.step);
    if !(t0.is_finite() && stop.is_finite() && h.is_finite()) || h <= 0.0 || stop < t0 {
        return Err(MasterError::Experiment(format!(
            "need finite start ≤ stop and step > 0, got start {t0}, stop {stop}, step {h}"
        )));
    }
    let mut steps = ((stop - t0) / h).round();
    if t0 + steps * h > stop && !isclose(t0 + steps * h, stop) {
        steps -= 1.0;
    }
    if steps > 1e12 {
        return Err(MasterError::Experiment(format!(
            "{steps} steps of {h} s from {t0} s to {stop} s are too many"
        )));
    }
    let planned_steps = steps.max(0.0) as u64;

    let progress = if options.progress {
        let pb = indicatif::ProgressBar::with_draw_target(
            Some(planned_steps),
            indicatif::ProgressDrawTarget::stderr(),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps ({eta})",
        ) {
            pb.set_style(style);
        }
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let logger: Logger = match &options.logger {
        Some(l) => Arc::clone(l),
        None => {
            let pb = progress.clone();
            Arc::new(move |r: &LogRecord<'_>| {
                pb.suspend(|| {
                    eprintln!(
                        "[{}] {} {}: {}",
                        r.instance, r.status, r.category, r.message
                    )
                });
            })
        }
    };

    // --- Load and instantiate every component -------------------------------------------
    let mut comps: Vec<Comp> = Vec::with_capacity(system.components.len());
    for spec in &system.components {
        let import = |source| MasterError::Import {
            component: spec.name.clone(),
            source,
        };
        let fmu = Fmu::open_source(&spec.fmu).map_err(import)?;
        let instance = fmu
            .instantiate(&spec.name, Arc::clone(&logger), false)
            .map_err(import)?;
        comps.push(Comp {
            name: spec.name.clone(),
            instance,
            fmu,
            inputs: Buffers::default(),
            outputs: Buffers::default(),
            links: Vec::new(),
            feeds: Vec::new(),
        });
    }

    // --- Check the declared connectors ----------------------------------------------------
    for (spec, comp) in system.components.iter().zip(&comps) {
        for connector in &spec.connectors {
            let origin = format!(
                "{}: line {}: connector \"{}\" of component \"{}\"",
                spec.origin.file.display(),
                connector.line,
                connector.name,
                spec.name
            );
            let var = comp.variable(&connector.name, &origin)?;
            let Some(declared) = connector.kind_type else {
                continue;
            };
            let matches = match declared {
                ConnectorType::Real => var.kind == VariableType::Real,
                ConnectorType::Integer => {
                    matches!(var.kind, VariableType::Integer | VariableType::Enumeration)
                }
                ConnectorType::Enumeration => var.kind == VariableType::Enumeration,
                ConnectorType::Boolean => var.kind == VariableType::Boolean,
                ConnectorType::String => var.kind == VariableType::String,
                ConnectorType::Binary => false,
            };
            if !matches {
                return Err(MasterError::Variable {
                    origin,
                    message: format!(
                        "declared as {declared:?} but variable \"{}\" of \"{}\" is {:?}",
                        var.name, spec.name, var.kind
                    ),
                });
            }
        }
    }

    // --- Resolve connections -------------------------------------------------------------
    let names: Vec<String> = comps.iter().map(|c| c.name.clone()).collect();
    let index_of = |name: &str| names.iter().position(|c| c == name);
    let mut edges = Vec::new();
    let mut fed: Vec<(usize, u32, Kind, String)> = Vec::new();
    for c in &system.connections {
        let unknown = |element: &str| MasterError::Variable {
            origin: c.origin.clone(),
            message: format!("no component \"{element}\""),
        };
        let s = index_of(&c.start_element).ok_or_else(|| unknown(&c.start_element))?;
        let d = index_of(&c.end_element).ok_or_else(|| unknown(&c.end_element))?;
        let sv = comps[s].variable(&c.start_connector, &c.origin)?.clone();
        let dv = comps[d].variable(&c.end_connector, &c.origin)?.clone();
        let bad = |message: String| MasterError::Variable {
            origin: c.origin.clone(),
            message,
        };
        let (Some(sk), Some(dk)) = (kind_of(&sv), kind_of(&dv)) else {
            return Err(bad(format!(
                "{}.{} → {}.{}: String connections are not supported",
                c.start_element, c.start_connector, c.end_element, c.end_connector
            )));
        };
        let compatible = sk == dk || dk == Kind::Real;
        if !compatible {
            return Err(bad(format!(
                "{}.{} ({sk:?}) cannot feed {}.{} ({dk:?})",
                c.start_element, c.start_connector, c.end_element, c.end_connector
            )));
        }
        if (c.factor != 1.0 || c.offset != 0.0) && dk != Kind::Real {
            return Err(bad(format!(
                "a linear transformation needs a Real destination, {}.{} is {dk:?}",
                c.end_element, c.end_connector
            )));
        }
        if !matches!(
            sv.causality,
            Causality::Output
                | Causality::CalculatedParameter
                | Causality::Parameter
                | Causality::Local
        ) {
            return Err(bad(format!(
                "{}.{} has causality {:?} and cannot be the start of a connection",
                c.start_element, c.start_connector, sv.causality
            )));
        }
        if dv.causality != Causality::Input {
            return Err(bad(format!(
                "{}.{} has causality {:?}; only inputs can be the end of a connection",
                c.end_element, c.end_connector, dv.causality
            )));
        }
        if let Some((_, _, _, first)) = fed
            .iter()
            .find(|(k, vr, kind, _)| *k == d && *vr == dv.value_reference && *kind == dk)
        {
            return Err(bad(format!(
                "{}.{} is already fed by {first}",
                c.end_element, c.end_connector
            )));
        }
        fed.push((d, dv.value_reference, dk, c.origin.clone()));
        let source_slot = comps[s].outputs.slot(sk, sv.value_reference);
        let slot = comps[d].inputs.slot(dk, dv.value_reference);
        comps[d].links.push(Link {
            source: s,
            source_kind: sk,
            source_slot,
            kind: dk,
            slot,
            factor: c.factor,
            offset: c.offset,
        });
        edges.push((s, d));
    }

    // --- Resolve the system's own input connectors ---------------------------------------
    // (name, [(component, kind, slot, factor, offset, interpolation)])
    type Target = (usize, Kind, usize, f64, f64, Interpolation);
    let mut system_inputs: Vec<(String, Vec<Target>)> = Vec::new();
    for si in &system.system_inputs {
        let bad = |message: String| MasterError::Variable {
            origin: si.origin.clone(),
            message,
        };
        let k =
            index_of(&si.element).ok_or_else(|| bad(format!("no component \"{}\"", si.element)))?;
        let var = comps[k].variable(&si.connector, &si.origin)?.clone();
        if var.causality != Causality::Input {
            return Err(bad(format!(
                "system input \"{}\" → {}.{}: only inputs can be fed",
                si.name, si.element, si.connector
            )));
        }
        let kind = kind_of(&var)
            .ok_or_else(|| bad(format!("String variable \"{}\" cannot be fed", var.name)))?;
        if (si.factor != 1.0 || si.offset != 0.0) && kind != Kind::Real {
            return Err(bad(format!(
                "a linear transformation needs a Real destination, {}.{} is {kind:?}",
                si.element, si.connector
            )));
        }
        if let Some((_, _, _, first)) = fed
            .iter()
            .find(|(d, vr, kd, _)| *d == k && *vr == var.value_reference && *kd == kind)
        {
            return Err(bad(format!(
                "{}.{} is already fed by {first}",
                si.element, si.connector
            )));
        }
        fed.push((k, var.value_reference, kind, si.origin.clone()));
        let slot = comps[k].inputs.slot(kind, var.value_reference);
        // Until a CSV column drives it, the system input is 0.
        let initial = if kind == Kind::Real { si.offset } else { 0.0 };
        comps[k].inputs.put(kind, slot, initial);
        let how = if var.kind == VariableType::Real
            && !matches!(
                var.variability,
                Variability::Discrete | Variability::Tunable
            ) {
            Interpolation::Linear
        } else {
            Interpolation::Hold
        };
        let target = (k, kind, slot, si.factor, si.offset, how);
        match system_inputs.iter_mut().find(|(n, _)| *n == si.name) {
            Some((_, targets)) => targets.push(target),
            None => system_inputs.push((si.name.clone(), vec![target])),
        }
    }

    // --- Resolve CSV inputs --------------------------------------------------------------
    for (ti, table) in options.inputs.iter().enumerate() {
        for (ci, (column, values)) in table.columns.iter().enumerate() {
            let origin = format!("{}: column \"{column}\"", table.path.display());
            let bad = |message: String| MasterError::Variable {
                origin: origin.clone(),
                message,
            };
            if let Some((_, targets)) = system_inputs.iter_mut().find(|(n, _)| n == column) {
                if targets.is_empty() {
                    return Err(bad(
                        "the system input is already driven by another column".into()
                    ));
                }
                for (k, kind, slot, factor, offset, how) in targets.drain(..) {
                    if kind == Kind::Integer
                        && let Some(v) = values
                            .iter()
                            .find(|v| v.fract() != 0.0 || v.abs() > f64::from(i32::MAX))
                    {
                        return Err(bad(format!(
                            "an Integer input of \"{}\" gets the non-integer value {v}",
                            comps[k].name
                        )));
                    }
                    comps[k].feeds.push(CsvFeed {
                        table: ti,
                        column: ci,
                        how,
                        kind,
                        slot,
                        factor,
                        offset,
                    });
                }
                continue;
            }
            let (k, var_name) = split_name(&comps, column, system.single_fmu)
                .ok_or_else(|| bad("names no component (expected component.variable)".into()))?;
            let var = comps[k].variable(&var_name, &origin)?.clone();
            if var.causality != Causality::Input && var.variability != Variability::Tunable {
                return Err(bad(format!(
                    "variable \"{}\" of \"{}\" is neither an input nor tunable",
                    var.name, comps[k].name
                )));
            }
            let kind = kind_of(&var)
                .ok_or_else(|| bad(format!("String variable \"{}\" cannot be driven", var.name)))?;
            if kind == Kind::Integer
                && let Some(v) = values
                    .iter()
                    .find(|v| v.fract() != 0.0 || v.abs() > f64::from(i32::MAX))
            {
                return Err(bad(format!(
                    "Integer variable \"{}\" gets the non-integer value {v}",
                    var.name
                )));
            }
            if let Some((_, _, _, first)) = fed
                .iter()
                .find(|(d, vr, kd, _)| *d == k && *vr == var.value_reference && *kd == kind)
            {
                return Err(bad(format!(
                    "\"{}.{}\" is already fed by {first}",
                    comps[k].name, var.name
                )));
            }
            fed.push((k, var.value_reference, kind, origin.clone()));
            let how = if var.kind == VariableType::Real
                && !matches!(
                    var.variability,
                    Variability::Discrete | Variability::Tunable
                ) {
                Interpolation::Linear
            } else {
                Interpolation::Hold
            };
            let slot = comps[k].inputs.slot(kind, var.value_reference);
            comps[k].feeds.push(CsvFeed {
                table: ti,
                column: ci,
                how,
                kind,
                slot,
                factor: 1.0,
                offset: 0.0,
            });
        }
    }

    // --- Resolve recorded columns ----------------------------------------------------------
    let mut columns = Vec::new();
    let mut header = vec!["time".to_string()];
    if options.record.is_empty() {
        for (k, comp) in comps.iter_mut().enumerate() {
            let outs: Vec<(Kind, u32, String)> = comp
                .fmu
                .model_description()
                .outputs()
                .filter_map(|v| kind_of(v).map(|kind| (kind, v.value_reference, v.name.clone())))
                .collect();
            for (kind, vr, name) in outs {
                let slot = comp.outputs.slot(kind, vr);
                columns.push(Column {
                    comp: k,
                    kind,
                    slot,
                });
                header.push(format!("{}.{name}", comp.name));
            }
        }
        for so in &system.system_outputs {
            let (kind, slot, k) = system_output_slot(&mut comps, so)?;
            columns.push(Column {
                comp: k,
                kind,
                slot,
            });
            header.push(so.name.clone());
        }
    } else {
        for wanted in &options.record {
            if let Some(so) = system.system_outputs.iter().find(|so| &so.name == wanted) {
                let (kind, slot, k) = system_output_slot(&mut comps, so)?;
                columns.push(Column {
                    comp: k,
                    kind,
                    slot,
                });
                header.push(so.name.clone());
                continue;
            }
            let origin = format!("--record {wanted}");
            let (k, var_name) = split_name(&comps, wanted, system.single_fmu).ok_or_else(|| {
                MasterError::Variable {
                    origin: origin.clone(),
                    message: "names no component (expected component.variable)".into(),
                }
            })?;
            let var = comps[k].variable(&var_name, &origin)?.clone();
            let kind = kind_of(&var).ok_or_else(|| MasterError::Variable {
                origin: origin.clone(),
                message: format!("String variable \"{}\" cannot be recorded", var.name),
            })?;
            let slot = comps[k].outputs.slot(kind, var.value_reference);
            columns.push(Column {
                comp: k,
                kind,
                slot,
            });
            header.push(format!("{}.{}", comps[k].name, var.name));
        }
    }
    header.push("status".to_string());

    let order = gauss_seidel_order(comps.len(), &edges);
    let order_names = order.iter().map(|&i| comps[i].name.clone()).collect();

    // --- Initialization ------------------------------------------------------------------
    let init = MasterError::Initialization;
    for c in comps.iter_mut() {
        c.instance
            .setup_experiment(None, t0, Some(stop))
            .map_err(init)?;
    }
    for (k, spec) in system.components.iter().enumerate() {
        for p in &spec.parameters {
            let origin = p.origin.to_string();
            let var = comps[k].variable(&p.name, &origin)?.clone();
            if var.variability == Variability::Constant {
                return Err(MasterError::Variable {
                    origin,
                    message: format!(
                        "variable \"{}\" of \"{}\" is a constant",
                        var.name, spec.name
                    ),
                });
            }
            let converted = match (&p.value, &p.unit) {
                (ParameterValue::Real(v), Some(unit)) => ParameterValue::Real(
                    convert_to_variable_unit(comps[k].fmu.model_description(), &var, *v, unit)
                        .map_err(|message| MasterError::Variable {
                            origin: origin.clone(),
                            message: format!("component \"{}\": {message}", spec.name),
                        })?,
                ),
                (value, _) => value.clone(),
            };
            let value =
                settable_value(&var, &converted).map_err(|message| MasterError::Variable {
                    origin: origin.clone(),
                    message: format!("component \"{}\": {message}", spec.name),
                })?;
            let vr = [var.value_reference];
            let inst = &mut comps[k].instance;
            match value {
                SetValue::Real(v) => inst.set_real(&vr, &[v]).map(|_| ()).map_err(init)?,
                SetValue::Integer(v) => inst.set_integer(&vr, &[v]).map(|_| ()).map_err(init)?,
                SetValue::Boolean(v) => inst.set_boolean(&vr, &[v]).map(|_| ()).map_err(init)?,
                SetValue::String(v) => match inst.set_string(&vr, &[v.as_str()]) {
                    Ok(_) => {}
                    Err(ImportError::Call(e)) => return Err(init(e)),
                    Err(source) => {
                        return Err(MasterError::Import {
                            component: spec.name.clone(),
                            source,
                        });
                    }
                },
            }
        }
    }
    for c in comps.iter_mut() {
        c.instance.enter_initialization_mode().map_err(init)?;
    }
    // Every output is read once first, so that a source not yet visited (in a cycle) offers
    // its initial value rather than zero.
    for c in comps.iter_mut() {
        c.get_outputs().map_err(init)?;
    }
    let mut located = Located::new(&options.inputs);
    for &k in &order {
        apply_feeds(&mut comps, &mut located, k, t0);
        comps[k].set_inputs().map_err(init)?;
        comps[k].get_outputs().map_err(init)?;
    }
    let mut worst = Status::Ok;
    for c in comps.iter_mut() {
        worst = worst.max(c.instance.exit_initialization_mode().map_err(init)?);
    }
    for c in comps.iter_mut() {
        worst = worst.max(c.get_outputs().map_err(init)?);
    }

    // --- Output header and first row -------------------------------------------------------
    let io = |source| MasterError::Output {
        path: out_path.to_path_buf(),
        source,
    };
    let mut out = std::io::BufWriter::with_capacity(1 << 16, out);
    let header_line: Vec<String> = header.iter().map(|h| csv_escape(h)).collect();
    writeln!(out, "{}", header_line.join(",")).map_err(io)?;
    // A row's values are every component's output buffers, one after another.
    let mut width = RowWidth::default();
    let mut starts = Vec::with_capacity(comps.len());
    for c in &comps {
        starts.push(width);
        width.reals += c.outputs.real.len();
        width.ints += c.outputs.int.len();
        width.bools += c.outputs.boolean.len();
    }
    let cells: Vec<CellKind> = columns
        .iter()
        .map(|c| {
            let start = starts[c.comp];
            match c.kind {
                Kind::Real => CellKind::Real(start.reals + c.slot),
                Kind::Integer => CellKind::Integer(start.ints + c.slot),
                Kind::Boolean => CellKind::Boolean(start.bools + c.slot),
            }
        })
        .collect();
    let (exchange, mut batch) = Exchange::new(width);
    record_row(&mut batch, t0, &comps, worst.code());
    let mut rows = 1u64;

    // --- Stepping --------------------------------------------------------------------------
    // The rows are formatted and written by a writer thread while the loop steps on
    // (`record`); the loop's time includes waiting for the writer to finish.
    let started = Instant::now();
    let tick = (planned_steps / 200).max(1);
    let mut stopped: Option<Stop> = None;
    let mut stop_row: Option<(f64, i32)> = None;
    let mut done = 0u64;
    let written = std::thread::scope(|scope| {
        let writer = scope.spawn(|| exchange.writer(RowFormatter::new(cells, width), &mut out));
        for n in 0..planned_steps {
            if !exchange.row_done(&mut batch) {
                break;
            }
            let t = t0 + n as f64 * h;
            let t_next = t0 + (n + 1) as f64 * h;
            let step = t_next - t;
            let result = match options.algorithm {
                Algorithm::Jacobi => jacobi_step(&mut comps, &mut located, t, step),
                Algorithm::GaussSeidel => {
                    gauss_seidel_step(&mut comps, &mut located, &order, t, step)
                }
            };
            match result {
                Ok(status) => {
                    record_row(&mut batch, t_next, &comps, status.code());
                    rows += 1;
                    done += 1;
                }
                Err(error) => {
                    stop_row = Some((t_next, error.status.code()));
                    stopped = Some(Stop { time: t, error });
                    break;
                }
            }
            if (n + 1) % tick == 0 {
                progress.set_position(n + 1);
            }
        }
        exchange.close(batch);
        writer
            .join()
            .unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    });
    written.map_err(io)?;
    if let Some((t, status)) = stop_row {
        write_stop_row(&mut out, t, columns.len(), status).map_err(io)?;
    }
    out.flush().map_err(io)?;
    let loop_time = started.elapsed();
    progress.finish_and_clear();

    // --- Termination -------------------------------------------------------------------------
    for c in comps.iter_mut() {
        let failed = stopped
            .as_ref()
            .is_some_and(|s| s.error.instance == c.name && s.error.status >= Status::Error);
        if !failed && let Err(e) = c.instance.terminate() {
            logger(&LogRecord {
                instance: &c.name,
                status: e.status,
                category: "master",
                message: &format!("{} during clean-up", e),
            });
        }
    }

    Ok(RunReport {
        steps: done,
        planned_steps,
        rows,
        stop: stopped,
        loop_time,
        order: order_names,
    })
}

fn system_output_slot(
    comps: &mut [Comp],
    so: &SystemPortSpec,
) -> Result<(Kind, usize, usize), MasterError> {
    let bad = |message: String| MasterError::Variable {
        origin: so.origin.clone(),
        message,
    };
    let k = comps
        .iter()
        .position(|c| c.name == so.element)
        .ok_or_else(|| bad(format!("no component \"{}\"", so.element)))?;
    let var = comps[k].variable(&so.connector, &so.origin)?.clone();
    let kind = kind_of(&var).ok_or_else(|| {
        bad(format!(
            "String variable \"{}\" cannot be recorded",
            var.name
        ))
    })?;
    let slot = comps[k].outputs.slot(kind, var.value_reference);
    Ok((kind, slot, k))
}

/// The input tables and where the current communication point falls in each: located once per
/// point and table, for every column of it.
struct Located<'a> {
    tables: &'a [InputTable],
    cursors: Vec<usize>,
    /// `(t.to_bits(), position)` of the last point located in each table.
    last: Vec<Option<(u64, Position)>>,
}

impl<'a> Located<'a> {
    fn new(tables: &'a [InputTable]) -> Self {
        Self {
            tables,
            cursors: vec![0; tables.len()],
            last: vec![None; tables.len()],
        }
    }

    fn position(&mut self, table: usize, t: f64) -> Position {
        match self.last[table] {
            Some((bits, position)) if bits == t.to_bits() => position,
            _ => {
                let position = locate(&self.tables[table].time, t, &mut self.cursors[table]);
                self.last[table] = Some((t.to_bits(), position));
                position
            }
        }
    }
}

fn apply_feeds(comps: &mut [Comp], located: &mut Located<'_>, k: usize, t: f64) {
    for l in 0..comps[k].links.len() {
        let link = comps[k].links[l];
        let v = comps[link.source]
            .outputs
            .get(link.source_kind, link.source_slot);
        let v = if link.kind == Kind::Real {
            link.factor * v + link.offset
        } else {
            v
        };
        comps[k].inputs.put(link.kind, link.slot, v);
    }
    let comp = &mut comps[k];
    for feed in &comp.feeds {
        let position = located.position(feed.table, t);
        let values = &located.tables[feed.table].columns[feed.column].1;
        let v = value_at(values, &position, feed.how);
        let v = if feed.kind == Kind::Real {
            feed.factor * v + feed.offset
        } else {
            v
        };
        comp.inputs.put(feed.kind, feed.slot, v);
    }
}

fn jacobi_step(
    comps: &mut [Comp],
    located: &mut Located<'_>,
    t: f64,
    step: f64,
) -> Result<Status, CallError> {
    let mut worst = Status::Ok;
    for k in 0..comps.len() {
        // Outputs are re-read only after every component has stepped, so every link reads t_n.
        apply_feeds(comps, located, k, t);
        worst = worst.max(comps[k].set_inputs()?);
        worst = worst.max(comps[k].instance.do_step(t, step)?);
    }
    for c in comps.iter_mut() {
        worst = worst.max(c.get_outputs()?);
    }
    Ok(worst)
}

fn gauss_seidel_step(
    comps: &mut [Comp],
    located: &mut Located<'_>,
    order: &[usize],
    t: f64,
    step: f64,
) -> Result<Status, CallError> {
    let mut worst = Status::Ok;
    for &k in order {
        apply_feeds(comps, located, k, t);
        worst = worst.max(comps[k].set_inputs()?);
        worst = worst.max(comps[k].instance.do_step(t, step)?);
        worst = worst.max(comps[k].get_outputs()?);
    }
    Ok(worst)
}

/// Copies one row's values (every component's output buffers) into the batch the writer
/// thread formats.
fn record_row(batch: &mut Batch, t: f64, comps: &[Comp], status: i32) {
    batch.start_row(t);
    for c in comps {
        batch.reals(&c.outputs.real);
        batch.integers(&c.outputs.int);
        batch.booleans(&c.outputs.boolean);
    }
    batch.end_row(status);
}

fn write_stop_row(
    out: &mut impl Write,
    t: f64,
    columns: usize,
    status: i32,
) -> std::io::Result<()> {
    write_real(out, t)?;
    for _ in 0..columns {
        out.write_all(b",NaN")?;
    }
    writeln!(out, ",{status}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_seidel_order_is_topological_with_documented_ties() {
        // 0 → 2, 1 → 2, 2 → 3: ready are 0 and 1, the first declared goes first.
        assert_eq!(
            gauss_seidel_order(4, &[(2, 3), (0, 2), (1, 2)]),
            [0, 1, 2, 3]
        );
        // 3 → 0: component 3 must come before 0.
        assert_eq!(gauss_seidel_order(4, &[(3, 0)]), [1, 2, 3, 0]);
        // A cycle 0 ↔ 1 fed by 2: 2 first, then the cycle broken at 0.
        assert_eq!(gauss_seidel_order(3, &[(0, 1), (1, 0), (2, 0)]), [2, 0, 1]);
        // Self-loop ignored.
        assert_eq!(gauss_seidel_order(2, &[(1, 1), (1, 0)]), [1, 0]);
    }

    #[test]
    fn parameter_units_are_converted_with_the_fmus_unit_definitions() {
        let md = crankcheck_fmi2_import::ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="g">
  <UnitDefinitions>
    <Unit name="K"><BaseUnit K="1"/><DisplayUnit name="degC" offset="-273.15"/></Unit>
    <Unit name="rad/s"><BaseUnit s="-1" rad="1"/><DisplayUnit name="rpm" factor="9.549296585513721"/></Unit>
    <Unit name="deg/s"><BaseUnit s="-1" rad="1" factor="0.017453292519943295"/></Unit>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="oil" valueReference="0" causality="parameter" variability="fixed"><Real start="0" unit="K"/></ScalarVariable>
    <ScalarVariable name="w" valueReference="1" causality="parameter" variability="fixed"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="2" causality="parameter" variability="fixed"><Real start="0"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#,
        )
        .unwrap();
        let oil = md.variable("oil").unwrap();
        let w = md.variable("w").unwrap();
        // 70 degC = 343.15 K (display = value − 273.15).
        assert_eq!(
            convert_to_variable_unit(&md, oil, 70.0, "degC").unwrap(),
            70.0 + 273.15
        );
        assert_eq!(
            convert_to_variable_unit(&md, oil, 300.0, "K").unwrap(),
            300.0
        );
        // 3000 rpm = 3000 / 9.549296585513721 rad/s = 100·π rad/s.
        let r = convert_to_variable_unit(&md, w, 3000.0, "rpm").unwrap();
        assert!((r - 100.0 * std::f64::consts::PI).abs() < 1e-12, "{r}");
        // 180 deg/s = π rad/s through the base units.
        let r = convert_to_variable_unit(&md, w, 180.0, "deg/s").unwrap();
        assert!((r - std::f64::consts::PI).abs() < 1e-15, "{r}");
        // No unit on the variable: the value is used as it is.
        assert_eq!(
            convert_to_variable_unit(&md, md.variable("g").unwrap(), 2.0, "N").unwrap(),
            2.0
        );
        // Incompatible or unknown units are refused with both names.
        let err = convert_to_variable_unit(&md, oil, 1.0, "rpm").unwrap_err();
        assert!(
            err.contains("\"oil\" is in K") && err.contains("rpm"),
            "{err}"
        );
    }

    #[test]
    fn reals_are_written_to_read_back_exactly() {
        for v in [
            0.1,
            1.0 / 3.0,
            1e-7,
            1e300,
            -2.5e-310,
            123456.789,
            0.0,
            1e16,
        ] {
            let mut s = Vec::new();
            write_real(&mut s, v).unwrap();
            let text = String::from_utf8(s).unwrap();
            assert_eq!(text.parse::<f64>().unwrap(), v, "{text}");
            assert!(text.len() < 30, "{text}");
        }
    }
}
