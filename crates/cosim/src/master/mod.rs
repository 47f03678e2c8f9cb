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
//! steps `N` must reach the stop time, `t0 + N·h = stop` (`math.isclose` tolerance): a step that
//! does not divide the run (or is longer than it) is refused, as is one smaller than a million
//! times the spacing of `f64` numbers at the run's largest time (the steps would not be `h`
//! long). Before every step the observer's cancellation flag is checked.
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
//!
//! Two early ends are no errors:
//! - the model asks to end the run: `fmi2DoStep` returns `fmi2Discard` and
//!   `fmi2GetBooleanStatus(fmi2Terminated)` is true (as in the Modelica Reference FMU `Stair`).
//!   Every component's outputs are read again and written as a last row at that component's
//!   `fmi2LastSuccessfulTime` with status 2, as `fmpy.simulate_fmu` records it; the run ends
//!   normally ([`EarlyEnd::Terminated`]);
//! - the caller cancels (SIGINT/SIGTERM): the last row, at the point the next step would have
//!   reached, has `NaN` in every variable and status [`STATUS_CANCELLED`] (−1)
//!   ([`EarlyEnd::Cancelled`]).
//!
//! Numeric cells are plain numbers; String variables are quoted cells (`"a ""b"""`), so the
//! file stays readable by pandas, numpy and fmpy. String inputs come from text columns of the
//! input files (sample-and-hold); String connections between components are not supported.
//!
//! # Performance
//! Value references and buffers are resolved once; the stepping loop does not allocate (except
//! to copy String values, when String variables are set or recorded); each
//! component gets at most one batched `fmi2Set*`/`fmi2Get*` call per type and step. The loop
//! only copies each row's values; a writer thread formats and writes them (`record`), so the
//! text formatting overlaps the stepping when a second core is free.

mod component;
mod init;
mod output;
mod parameters;
mod resolve;
mod spec;
mod stepping;

use std::io::Write;
use std::path::Path;

use crankcheck_fmi2_import::stderr_logger;

pub use crankcheck_fmi2_import::{LogRecord, Logger};
pub use parameters::convert_to_variable_unit;
pub use spec::{
    Algorithm, ComponentSpec, ConnectionSpec, EarlyEnd, MasterError, RunOptions, RunReport,
    STATUS_CANCELLED, Stop, SystemPortSpec, SystemSpec,
};
pub use stepping::gauss_seidel_order;

use resolve::System;
use stepping::{Located, plan_steps};

/// What a run tells its caller while it steps.
///
/// The methods are called from the stepping loop's thread; they should be cheap. The progress
/// methods are called only when [`RunOptions::progress`] is set; [`Observer::cancelled`]
/// always.
pub trait Observer: Sync {
    /// The stepping starts; `planned_steps` steps follow.
    fn started(&self, _planned_steps: u64) {}
    /// `steps_done` steps are done (called about 200 times per run).
    fn progressed(&self, _steps_done: u64) {}
    /// The stepping has ended and the output is flushed.
    fn finished(&self) {}
    /// True once the run is to stop (checked between phases and before every step; a signal
    /// handler sets the flag behind it). The run then ends as [`EarlyEnd::Cancelled`].
    fn cancelled(&self) -> bool {
        false
    }
}

/// An observer that ignores everything.
pub struct Unobserved;

impl Observer for Unobserved {}

/// Runs the system and writes the CSV to `out` (`out_path` names it in errors).
pub fn run(
    system: &SystemSpec,
    options: &RunOptions,
    out: &mut (dyn Write + Send),
    out_path: &Path,
) -> Result<RunReport, MasterError> {
    run_observed(system, options, &Unobserved, out, out_path)
}

/// [`run`], telling `observer` how far it got (when `options.progress` is set).
///
/// The phases: check the experiment, resolve the system (load, instantiate, resolve every
/// name), initialize, write the header, step and record, terminate.
pub fn run_observed(
    system: &SystemSpec,
    options: &RunOptions,
    observer: &dyn Observer,
    out: &mut (dyn Write + Send),
    out_path: &Path,
) -> Result<RunReport, MasterError> {
    let plan = plan_steps(options)?;
    let logger = options.logger.clone().unwrap_or_else(stderr_logger);
    let mut sys = System::resolve(system, options, &logger)?;
    if observer.cancelled() {
        return Err(MasterError::Cancelled);
    }
    let order = sys
        .order
        .iter()
        .map(|&i| sys.comps[i].name.clone())
        .collect();
    let mut located = Located::new(&options.inputs);
    let first_status = sys.initialize(system, &mut located, plan.t0, plan.stop)?;
    if observer.cancelled() {
        sys.terminate(None, &logger);
        return Err(MasterError::Cancelled);
    }
    let io = |source| MasterError::Output {
        path: out_path.to_path_buf(),
        source,
    };
    let mut out = std::io::BufWriter::with_capacity(1 << 16, out);
    output::write_header(&mut out, &sys.header).map_err(io)?;
    let progress = Progress {
        observer,
        shown: options.progress,
    };
    progress.started(plan.planned_steps);
    let stepped = sys.step_all(
        &plan,
        options.algorithm,
        &mut located,
        &progress,
        first_status,
        &mut out,
    );
    progress.finished();
    let stepped = stepped.map_err(io)?;
    sys.terminate(stepped.stop.as_ref(), &logger);
    Ok(RunReport {
        steps: stepped.done,
        planned_steps: plan.planned_steps,
        rows: stepped.rows,
        stop: stepped.stop,
        end: stepped.end,
        loop_time: stepped.loop_time,
        order,
    })
}

/// The caller's observer, told of the progress only when it is to be shown.
struct Progress<'a> {
    observer: &'a dyn Observer,
    shown: bool,
}

impl Observer for Progress<'_> {
    fn started(&self, planned_steps: u64) {
        if self.shown {
            self.observer.started(planned_steps);
        }
    }

    fn progressed(&self, steps_done: u64) {
        if self.shown {
            self.observer.progressed(steps_done);
        }
    }

    fn finished(&self) {
        if self.shown {
            self.observer.finished();
        }
    }

    fn cancelled(&self) -> bool {
        self.observer.cancelled()
    }
}
