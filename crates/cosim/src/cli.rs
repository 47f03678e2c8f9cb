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

use std::path::{Path, PathBuf};

use crankcheck_fmi2_import::{
    FmuSource, ImportError, Logger, read_model_description, read_model_description_of,
};

use crate::input::{InputError, InputTable};
pub use crate::master::Algorithm;
use crate::master::{self, MasterError, Observer, RunOptions, SystemSpec, Unobserved};
use crate::ssp::{SspError, SystemDescription};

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
    /// Process exit code: 0 when the run reached the stop time, 1 when an FMU stopped it
    /// with `fmi2Discard` or `fmi2Error` (the CSV then holds the rows up to that point and a
    /// last row marking the stop).
    pub exit_code: i32,
    /// Human-readable summary of the run.
    pub summary: String,
    /// The master's report.
    pub report: master::RunReport,
}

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
    /// Process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        2
    }
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

struct Plan {
    system: SystemSpec,
    start: Option<f64>,
    stop: Option<f64>,
    step: Option<f64>,
    fmus: Vec<FmuSource>,
    // Keeps an unpacked .ssp alive during the run.
    _ssd: Option<SystemDescription>,
}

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
            _ssd: None,
        })
    } else if has_extension(path, "ssd") || has_extension(path, "ssp") {
        let ssd = SystemDescription::open(path)?;
        Ok(Plan {
            system: SystemSpec::from_ssp(&ssd),
            start: ssd.start_time,
            stop: ssd.stop_time,
            step: ssd.step_size,
            fmus: ssd.components.iter().map(|c| c.source.clone()).collect(),
            _ssd: Some(ssd),
        })
    } else {
        Err(CosimError::Usage(format!(
            "{}: expected an .ssd, .ssp or .fmu file",
            path.display()
        )))
    }
}

/// The output file, written only once emptying it (if it held a previous result) is done.
struct EmptiedFirst<'a, 'scope> {
    file: &'a std::fs::File,
    emptying: Option<std::thread::ScopedJoinHandle<'scope, std::io::Result<()>>>,
}

impl EmptiedFirst<'_, '_> {
    /// Waits for the file to be empty.
    fn ready(&mut self) -> std::io::Result<()> {
        match self.emptying.take() {
            Some(emptying) => emptying
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic)),
            None => Ok(()),
        }
    }
}

impl std::io::Write for EmptiedFirst<'_, '_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.ready()?;
        self.file.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.ready()?;
        self.file.flush()
    }
}

/// What the caller of [`run_with`] hears during a run.
pub struct Hooks<'a> {
    /// Told of the progress (unless `--quiet`).
    pub observer: &'a dyn Observer,
    /// Receives the FMUs' log messages (default: stderr).
    pub logger: Option<Logger>,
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

/// Runs `crankcheck cosim`, reporting through `hooks`.
pub fn run_with(args: &CosimArgs, hooks: &Hooks<'_>) -> Result<CosimOutcome, CosimError> {
    let plan = plan(&args.system)?;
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
    let step = step.unwrap_or((stop - start) / 500.0);

    let inputs = args
        .input
        .iter()
        .map(|p| InputTable::read(p))
        .collect::<Result<Vec<_>, _>>()?;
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

    let output_error = |e| CosimError::Output {
        path: args.output.clone(),
        source: e,
    };
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(false)
        .open(&args.output)
        .map_err(output_error)?;
    let previous = file.metadata().map_err(output_error)?;
    let run = std::thread::scope(|scope| {
        // A previous result in the file is removed on a second thread while the FMUs are
        // loaded (freeing its blocks can take milliseconds); the first write waits for it, and
        // a run that fails before writing leaves the scope only once it is done.
        let emptying =
            (previous.is_file() && previous.len() > 0).then(|| scope.spawn(|| file.set_len(0)));
        let mut out = EmptiedFirst {
            file: &file,
            emptying,
        };
        master::run_observed(
            &plan.system,
            &options,
            hooks.observer,
            &mut out,
            &args.output,
        )
    });
    let report = match run {
        Ok(r) => r,
        Err(e) => {
            drop(file);
            // Nothing was computed; do not leave an empty file behind.
            if std::fs::metadata(&args.output).is_ok_and(|m| m.len() == 0) {
                let _ = std::fs::remove_file(&args.output);
            }
            return Err(e.into());
        }
    };
    let per_step = if report.steps > 0 {
        report.loop_time.as_secs_f64() / report.steps as f64 * 1e6
    } else {
        0.0
    };
    let algorithm = match args.algorithm {
        Algorithm::Jacobi => "Jacobi",
        Algorithm::GaussSeidel => "Gauss–Seidel",
    };
    let (exit_code, summary) = match &report.stop {
        None => (
            0,
            format!(
                "{} steps of {step} s from {start} s to {} s ({algorithm}); {} rows written to {} ({:.3} s, {per_step:.2} µs per step)",
                report.steps,
                start + report.steps as f64 * step,
                report.rows,
                args.output.display(),
                report.loop_time.as_secs_f64(),
            ),
        ),
        Some(s) => (
            1,
            format!(
                "stopped in the step from t = {} s: {}; {} rows up to t = {} s kept in {} (the last row, status {}, marks the stop)",
                s.time,
                s.error,
                report.rows,
                s.time,
                args.output.display(),
                s.error.status.code(),
            ),
        ),
    };
    Ok(CosimOutcome {
        exit_code,
        summary,
        report,
    })
}
