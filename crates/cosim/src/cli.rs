//! The `crankcheck cosim` subcommand's work: from its arguments to a finished run.
//!
//! The command line itself (parsing, the progress bar, signals) is the binary's; this module
//! takes the parsed arguments and reports through a [`master::Observer`].
//!
//! `crankcheck cosim SYSTEM.ssd|SYSTEM.ssp|MODEL.fmu [--start-time T0] [--stop-time T]
//! [--step H] [--algorithm jacobi|gauss-seidel] [--output out.csv] [--input in.csv]…
//! [--record comp.var,…] [--quiet]`
//!
//! Defaults: start and stop from the SSD's `DefaultExperiment` (a single FMU: its own
//! `DefaultExperiment`), else 0 and 1 s; the step from `--step`, else the SSD's
//! `FixedStepMaster@stepSize`, else the smallest `DefaultExperiment@stepSize` of the FMUs, else
//! (stop − start)/500. A single FMU runs as a system of one component named after the file
//! (`CrankshaftTorqueDVM.fmu` → columns `CrankshaftTorqueDVM.crankshaftTorque`, …); its input
//! columns and `--record` names may then omit the component prefix.
//!
//! The step must divide the run: `start + N·step = stop` (`math.isclose` tolerance), else the
//! run is refused; there is no shorter last step. The output file is protected as
//! [`crate::out_file`] describes: never one of the inputs, never emptied before the first row
//! is ready, never removed unless the run created it.
//!
//! A caller may add start values of a single FMU's parameters and input tables held in
//! memory ([`Supplied`], [`run_supplied`]); `crankcheck cosim --log` uses this to replay a
//! measurement log into the DVM FMU.
//!
//! Exit codes: 0 the stop time was reached, or a component asked to end the run
//! (`fmi2Terminated` after `fmi2Discard`); 1 an FMU stopped it with `fmi2Discard` or
//! `fmi2Error`; 2 the run could not start or its output could not be written; 130 cancelled
//! (the binary reports 128 + the signal's number: 130 for SIGINT, 143 for SIGTERM).

use std::path::{Path, PathBuf};

use crankcheck_fmi2_import::model_description::{Causality, VariableType};
use crankcheck_fmi2_import::{
    FmuSource, ImportError, Logger, read_model_description, read_model_description_of,
};

use crate::input::{InputError, InputTable};
pub use crate::master::Algorithm;
use crate::master::{
    self, EarlyEnd, MasterError, Observer, RunOptions, RunReport, STATUS_CANCELLED, SystemSpec,
    Unobserved,
};
use crate::num::short;
use crate::out_file::{OutputFile, SameFileError, refuse_inputs};
use crate::ssp::{Parameter, SspError, SystemDescription};

/// Arguments of `crankcheck cosim` (the binary parses them; see its `--help`).
#[derive(Debug, Clone)]
pub struct CosimArgs {
    /// System to run: an SSP system description (`.ssd`), an SSP archive (`.ssp`) or a single FMU (`.fmu`).
    pub system: PathBuf,
    /// Stop time in s (default: the DefaultExperiment's, else 1 s).
    pub stop_time: Option<f64>,
    /// Start time in s (default: the DefaultExperiment's, else 0).
    pub start_time: Option<f64>,
    /// Communication step in s (default: FixedStepMaster stepSize, else the FMUs' DefaultExperiment stepSize, else (stop − start)/500).
    pub step: Option<f64>,
    /// Coupling algorithm.
    pub algorithm: Algorithm,
    /// Output CSV file (`time`, then `component.variable` columns, then `status`).
    pub output: PathBuf,
    /// Input CSV files driving component inputs (time first, columns `component.variable`).
    pub input: Vec<PathBuf>,
    /// Variables to record (`component.variable`, comma-separated or repeated); default: every output of every component.
    pub record: Vec<String>,
    /// Show no progress bar.
    pub quiet: bool,
}

/// How a co-simulation run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct CosimOutcome {
    /// Process exit code: 0 when the run reached the stop time or a component asked to end
    /// it, 1 when an FMU stopped it with `fmi2Discard` or `fmi2Error` (the CSV then holds the
    /// rows up to that point and a last row marking the stop), [`EXIT_CANCELLED`] when it was
    /// cancelled (rows kept, a last row marking the stop).
    pub exit_code: i32,
    /// Human-readable summary of the run.
    pub summary: String,
    /// The master's report.
    pub report: master::RunReport,
}

/// Exit code of a cancelled run (as after SIGINT).
pub const EXIT_CANCELLED: i32 = 130;

/// Errors that prevent a run from starting or from writing its results (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// The command line is inconsistent.
    #[error("{0}")]
    Usage(String),
    /// The system description is wrong.
    #[error(transparent)]
    Ssp(#[from] SspError),
    /// An FMU could not be read.
    #[error(transparent)]
    Import(#[from] ImportError),
    /// An input file is wrong.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The master refused the system or could not initialize it.
    #[error(transparent)]
    Master(#[from] MasterError),
    /// The output is one of the inputs.
    #[error(transparent)]
    SameFile(#[from] SameFileError),
    /// The output file could not be created.
    #[error("{path}: {source}")]
    Output {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

impl CosimError {
    /// Process exit code for this error: [`EXIT_CANCELLED`] for a run cancelled before its
    /// first step, else 2.
    pub fn exit_code(&self) -> i32 {
        match self {
            CosimError::Master(MasterError::Cancelled) => EXIT_CANCELLED,
            _ => 2,
        }
    }
}

/// What the caller of [`run_with`] hears during a run.
pub struct Hooks<'a> {
    /// Told of the progress (unless `--quiet`) and asked whether to stop.
    pub observer: &'a dyn Observer,
    /// Receives the FMUs' log messages (default: stderr).
    pub logger: Option<Logger>,
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

/// The system to run and what its files say about the experiment.
struct Plan {
    system: SystemSpec,
    start: Option<f64>,
    stop: Option<f64>,
    step: Option<f64>,
    fmus: Vec<FmuSource>,
    /// Every file the run reads (the output must be none of them).
    inputs: Vec<PathBuf>,
    // Keeps an unpacked .ssp alive during the run.
    _ssd: Option<SystemDescription>,
}

/// Reads the system: a single FMU, or an `.ssd`/`.ssp`.
fn plan(path: &Path) -> Result<Plan, CosimError> {
    if has_extension(path, "fmu") || path.join("modelDescription.xml").is_file() {
        let md = read_model_description(path)?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .filter(|s| !s.is_empty())
            .unwrap_or_else(|| md.model_name.clone());
        let de = md.default_experiment.unwrap_or_default();
        Ok(Plan {
            system: SystemSpec::single(&name, path),
            start: de.start_time,
            stop: de.stop_time,
            step: de.step_size,
            fmus: Vec::new(),
            inputs: vec![path.to_path_buf()],
            _ssd: None,
        })
    } else if has_extension(path, "ssd") || has_extension(path, "ssp") {
        let ssd = SystemDescription::open(path)?;
        let mut inputs = vec![path.to_path_buf()];
        for c in &ssd.components {
            inputs.push(match &c.source {
                FmuSource::Path(p) => p.clone(),
                FmuSource::Packed { archive, .. } => archive.clone(),
            });
            inputs.extend(c.parameters.iter().map(|p| p.origin.file.clone()));
        }
        Ok(Plan {
            system: SystemSpec::from_ssp(&ssd),
            start: ssd.start_time,
            stop: ssd.stop_time,
            step: ssd.step_size,
            fmus: ssd.components.iter().map(|c| c.source.clone()).collect(),
            inputs,
            _ssd: Some(ssd),
        })
    } else {
        Err(CosimError::Usage(format!(
            "{}: expected an .ssd, .ssp or .fmu file",
            path.display()
        )))
    }
}

/// Start, stop and step: the command line's, else the system's, else the FMUs' smallest
/// `DefaultExperiment@stepSize`, else (stop − start)/500.
fn experiment(args: &CosimArgs, plan: &Plan) -> Result<(f64, f64, f64), CosimError> {
    let start = args.start_time.or(plan.start).unwrap_or(0.0);
    let stop = args.stop_time.or(plan.stop).unwrap_or(1.0);
    let mut step = args.step.or(plan.step);
    if step.is_none() {
        for fmu in &plan.fmus {
            let md = read_model_description_of(fmu)?;
            if let Some(h) = md.default_experiment.and_then(|d| d.step_size) {
                step = Some(step.map_or(h, |s: f64| s.min(h)));
            }
        }
    }
    Ok((start, stop, step.unwrap_or((stop - start) / 500.0)))
}

/// The names an input column may give the String variables of the components
/// (`component.variable`; for a single FMU also the plain name): those columns are read as
/// text.
fn string_variables(plan: &Plan) -> Result<Vec<String>, CosimError> {
    let mut names = Vec::new();
    for component in &plan.system.components {
        let md =
            read_model_description_of(&component.fmu).map_err(|source| MasterError::Import {
                component: component.name.clone(),
                source,
            })?;
        for v in md
            .model_variables
            .iter()
            .filter(|v| v.kind == VariableType::String)
        {
            names.push(format!("{}.{}", component.name, v.name));
            if plan.system.single_fmu {
                names.push(v.name.clone());
            }
        }
    }
    Ok(names)
}

/// Runs `crankcheck cosim` without progress reports, FMU messages to stderr.
pub fn run(args: &CosimArgs) -> Result<CosimOutcome, CosimError> {
    run_with(
        args,
        &Hooks {
            observer: &Unobserved,
            logger: None,
        },
    )
}

/// What a caller supplies in memory, besides the files named in [`CosimArgs`]: start values
/// of a single FMU's parameters and input tables (e.g. built from a measurement log).
#[derive(Debug, Clone, Default)]
pub struct Supplied {
    /// Parameter bindings of a single FMU, set after those of the files (so they win).
    pub parameters: Vec<Parameter>,
    /// Input tables, sampled like input files (after those of `--input`).
    pub inputs: Vec<InputTable>,
    /// Every file the supplied values were read from (the output must be none of them).
    pub read: Vec<PathBuf>,
}

/// The names of the inputs (`causality="input"`) of the FMU at `path`, in declaration order.
pub fn fmu_input_names(path: &Path) -> Result<Vec<String>, CosimError> {
    let md = read_model_description(path)?;
    Ok(md
        .model_variables
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name.clone())
        .collect())
}

/// Runs `crankcheck cosim`, reporting through `hooks`.
pub fn run_with(args: &CosimArgs, hooks: &Hooks<'_>) -> Result<CosimOutcome, CosimError> {
    run_supplied(args, Supplied::default(), hooks)
}

/// Runs `crankcheck cosim` with in-memory parameters and inputs besides the files of `args`,
/// reporting through `hooks`. Parameters are accepted for a single FMU only.
pub fn run_supplied(
    args: &CosimArgs,
    supplied: Supplied,
    hooks: &Hooks<'_>,
) -> Result<CosimOutcome, CosimError> {
    let mut plan = plan(&args.system)?;
    if !supplied.parameters.is_empty() {
        match plan.system.components.as_mut_slice() {
            [single] if plan.system.single_fmu => {
                single.parameters.extend(supplied.parameters);
            }
            _ => {
                return Err(CosimError::Usage(format!(
                    "{}: start values can be supplied to a single FMU only",
                    args.system.display()
                )));
            }
        }
    }
    let (start, stop, step) = experiment(args, &plan)?;
    let texts = if args.input.is_empty() {
        Vec::new()
    } else {
        string_variables(&plan)?
    };
    let is_text = |column: &str| texts.iter().any(|name| name == column);
    let inputs = args
        .input
        .iter()
        .map(|p| InputTable::read_with(p, &is_text))
        .collect::<Result<Vec<_>, _>>()?;
    let inputs = inputs.into_iter().chain(supplied.inputs).collect();
    let options = RunOptions {
        start_time: start,
        stop_time: stop,
        step,
        algorithm: args.algorithm,
        record: args.record.clone(),
        inputs,
        progress: !args.quiet,
        logger: hooks.logger.clone(),
    };
    let mut read = plan.inputs.clone();
    read.extend(args.input.iter().cloned());
    read.extend(supplied.read);
    refuse_inputs(&args.output, &read)?;
    let mut out = OutputFile::open(&args.output).map_err(|e| CosimError::Output {
        path: args.output.clone(),
        source: e,
    })?;
    let run = master::run_observed(
        &plan.system,
        &options,
        hooks.observer,
        &mut out,
        &args.output,
    );
    match run {
        Ok(report) => Ok(outcome(args, &options, report)),
        Err(e) => {
            // A run that wrote rows keeps them (an output error); otherwise nothing was
            // computed and a file the run created is not left behind.
            out.discard();
            Err(e.into())
        }
    }
}

/// The exit code and summary line of a finished run.
fn outcome(args: &CosimArgs, options: &RunOptions, report: RunReport) -> CosimOutcome {
    let (start, step) = (options.start_time, options.step);
    let output = args.output.display();
    let algorithm = match args.algorithm {
        Algorithm::Jacobi => "Jacobi",
        Algorithm::GaussSeidel => "Gauss–Seidel",
    };
    let steps = format!(
        "{} steps of {} s from {} s",
        report.steps,
        short(step),
        short(start)
    );
    let (exit_code, summary) = match (&report.stop, &report.end) {
        (Some(s), _) => (
            1,
            format!(
                "stopped in the step from t = {} s: {}; {} rows up to t = {} s kept in {output} (the last row, status {}, marks the stop)",
                short(s.time),
                s.error,
                report.rows,
                short(s.time),
                s.error.status.code(),
            ),
        ),
        (None, Some(EarlyEnd::Terminated { component, time })) => (
            0,
            format!(
                "{steps} ({algorithm}); component \"{component}\" ended the run at t = {} s (fmi2Terminated after fmi2Discard); {} rows written to {output} (the last row, status 2, holds the outputs then)",
                short(*time),
                report.rows,
            ),
        ),
        (None, Some(EarlyEnd::Cancelled { time })) => (
            EXIT_CANCELLED,
            format!(
                "cancelled after {steps}; {} rows up to t = {} s kept in {output} (the last row, status {STATUS_CANCELLED}, marks the stop)",
                report.rows,
                short(*time),
            ),
        ),
        (None, None) => {
            let per_step = if report.steps > 0 {
                report.loop_time.as_secs_f64() / report.steps as f64 * 1e6
            } else {
                0.0
            };
            (
                0,
                format!(
                    "{steps} to {} s ({algorithm}); {} rows written to {output} ({:.3} s, {per_step:.2} µs per step)",
                    short(start + report.steps as f64 * step),
                    report.rows,
                    report.loop_time.as_secs_f64(),
                ),
            )
        }
    };
    CosimOutcome {
        exit_code,
        summary,
        report,
    }
}
