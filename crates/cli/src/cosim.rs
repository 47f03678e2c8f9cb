//! `crankcheck cosim`: the command line of the co-simulation master (`crankcheck_cosim`).
//!
//! Parses the arguments, draws the progress bar on stderr (FMU messages are printed above
//! it), turns SIGINT and SIGTERM into a clean stop and maps the outcome to the exit code; the
//! run itself is [`crankcheck_cosim::cli::run_with`].
//!
//! A first SIGINT or SIGTERM only sets a flag: the master stops before its next step, keeps
//! the rows so far, marks the stop in the last row, removes its temporary folders, and the
//! process exits with 128 + the signal's number (130, 143). A second one ends the process at
//! once with that code.
//!
//! `--log LOG --vehicle vehicle.toml` replays a measurement log into the DVM FMU: the log is
//! read and mapped by [`super::replay`], then run by the same master with in-memory inputs and
//! start values.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use crankcheck_cosim::cli::{CosimArgs, EXIT_CANCELLED, Hooks, Supplied};
use crankcheck_cosim::master::{Algorithm, LogRecord, Logger, Observer};

use super::replay::{self, ReplayError};

/// Arguments of `crankcheck cosim`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    after_help = "Exit codes: 0 the stop time was reached or a model ended the run (fmi2Terminated), \
                  1 an FMU stopped it (fmi2Discard/fmi2Error; the rows so far are kept), 2 error, \
                  130/143 stopped by SIGINT/SIGTERM (the rows so far are kept)."
)]
pub struct CosimCommand {
    /// System to run: an SSP system description (`.ssd`), an SSP archive (`.ssp`) or a single FMU (`.fmu`).
    pub system: PathBuf,
    /// Stop time in s (default: the DefaultExperiment's, else 1 s).
    #[arg(long, allow_negative_numbers = true)]
    pub stop_time: Option<f64>,
    /// Start time in s (default: the DefaultExperiment's, else 0).
    #[arg(long, allow_negative_numbers = true)]
    pub start_time: Option<f64>,
    /// Communication step in s (default: FixedStepMaster stepSize, else the FMUs' DefaultExperiment stepSize, else (stop − start)/500). It must divide stop − start; a step that does not is refused.
    #[arg(long, allow_negative_numbers = true)]
    pub step: Option<f64>,
    /// Coupling algorithm.
    #[arg(long, default_value = "jacobi", value_parser = algorithm_parser())]
    pub algorithm: Algorithm,
    /// Output CSV file (`time`, then `component.variable` columns, then `status`). Never one of the inputs; an existing file is replaced only once the first row is ready.
    #[arg(long, short, default_value = "cosim.csv")]
    pub output: PathBuf,
    /// Input CSV files driving component inputs (time first, columns `component.variable`; a String variable's column is text).
    #[arg(long)]
    pub input: Vec<PathBuf>,
    /// Measurement log replayed into the DVM FMU (`SYSTEM` must be `CrankshaftTorqueDVM.fmu`): the columns `--vehicle` nominates drive the inputs of the same names, in SI units; its parameters and tables become the FMU's start values; the communication points are the log's samples (start, stop and step from the log unless given). Not combined with `--input`.
    #[arg(long, requires = "vehicle", conflicts_with = "input")]
    pub log: Option<PathBuf>,
    /// The `vehicle.toml` of `--log`: signal nomination, parameters and tables.
    #[arg(long, requires = "log")]
    pub vehicle: Option<PathBuf>,
    /// Variables to record (`component.variable`, comma-separated or repeated); default: every output of every component.
    #[arg(long, num_args = 1.., value_delimiter = ',')]
    pub record: Vec<String>,
    /// Show no progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// The `--algorithm` values, each with its description, parsed by [`Algorithm`]'s `FromStr`.
fn algorithm_parser() -> impl TypedValueParser<Value = Algorithm> {
    let values = Algorithm::ALL
        .iter()
        .map(|(_, name, help)| PossibleValue::new(*name).help(*help));
    PossibleValuesParser::new(values).try_map(|name| name.parse::<Algorithm>())
}

impl CosimCommand {
    /// The library's arguments and what `--log` supplies (its start, stop and step are the
    /// defaults of the command line's).
    fn to_args(&self) -> Result<(CosimArgs, Supplied), ReplayError> {
        let (mut start_time, mut stop_time, mut step) =
            (self.start_time, self.stop_time, self.step);
        let mut supplied = Supplied::default();
        if let (Some(log), Some(vehicle)) = (&self.log, &self.vehicle) {
            let replay = replay::prepare(&self.system, log, vehicle)?;
            start_time = start_time.or(Some(replay.start_s));
            stop_time = stop_time.or(Some(replay.stop_s));
            step = step.or(Some(replay.step_s));
            supplied = replay.supplied;
        }
        let args = CosimArgs {
            system: self.system.clone(),
            stop_time,
            start_time,
            step,
            algorithm: self.algorithm,
            output: self.output.clone(),
            input: self.input.clone(),
            record: self.record.clone(),
            quiet: self.quiet,
        };
        Ok((args, supplied))
    }
}

/// The progress bar (hidden until the stepping starts, cleared when it ends) and the signal
/// that cancels the run.
struct Bar {
    bar: indicatif::ProgressBar,
    /// The number of the first SIGINT/SIGTERM received, 0 before.
    signal: Arc<AtomicUsize>,
}

impl Bar {
    /// A bar on stderr, or a hidden one.
    fn new(visible: bool, signal: Arc<AtomicUsize>) -> Self {
        if !visible {
            return Self {
                bar: indicatif::ProgressBar::hidden(),
                signal,
            };
        }
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(0),
            indicatif::ProgressDrawTarget::stderr(),
        );
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} steps ({eta})",
        ) {
            bar.set_style(style);
        }
        Self { bar, signal }
    }

    /// FMU messages on stderr, printed above the bar.
    fn logger(&self) -> Logger {
        let bar = self.bar.clone();
        Arc::new(move |r: &LogRecord<'_>| {
            bar.suspend(|| {
                eprintln!(
                    "[{}] {} {}: {}",
                    r.instance, r.status, r.category, r.message
                )
            });
        })
    }
}

impl Observer for Bar {
    fn started(&self, planned_steps: u64) {
        self.bar.set_length(planned_steps);
    }

    fn progressed(&self, steps_done: u64) {
        self.bar.set_position(steps_done);
    }

    fn finished(&self) {
        self.bar.finish_and_clear();
    }

    fn cancelled(&self) -> bool {
        self.signal.load(Ordering::Relaxed) != 0
    }
}

/// The signals that cancel a run.
const SIGNALS: [i32; 2] = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM];

/// Installs the handlers: the first signal stores its number in `signal`, a second one ends
/// the process with 128 + its number. Returns the registrations, to be undone after the run.
fn catch_signals(signal: &Arc<AtomicUsize>) -> Vec<signal_hook::SigId> {
    let again = Arc::new(AtomicBool::new(false));
    let mut ids = Vec::new();
    for sig in SIGNALS {
        let registered = [
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&again)),
            signal_hook::flag::register(sig, Arc::clone(&again)),
            signal_hook::flag::register_usize(sig, Arc::clone(signal), sig as usize),
        ];
        for id in registered {
            match id {
                Ok(id) => ids.push(id),
                Err(e) => eprintln!("crankcheck: warning: cannot catch signal {sig}: {e}"),
            }
        }
    }
    ids
}

/// Runs `crankcheck cosim` and returns the exit code: the summary on stdout, an error on
/// stderr.
pub fn command(command: &CosimCommand) -> i32 {
    let (args, supplied) = match command.to_args() {
        Ok(prepared) => prepared,
        Err(error) => {
            eprintln!("crankcheck: error: {error}");
            return 2;
        }
    };
    let signal = Arc::new(AtomicUsize::new(0));
    let ids = catch_signals(&signal);
    let bar = Bar::new(!command.quiet, Arc::clone(&signal));
    let hooks = Hooks {
        observer: &bar,
        logger: Some(bar.logger()),
    };
    let code = match crankcheck_cosim::cli::run_supplied(&args, supplied, &hooks) {
        Ok(outcome) => {
            println!("{}", outcome.summary);
            outcome.exit_code
        }
        Err(error) => {
            eprintln!("crankcheck: error: {error}");
            error.exit_code()
        }
    };
    for id in ids {
        signal_hook::low_level::unregister(id);
    }
    match signal.load(Ordering::Relaxed) {
        0 => code,
        // Cancelled: 128 + the signal's number, as a shell reports a process it ended.
        sig if code == EXIT_CANCELLED => 128 + i32::try_from(sig).unwrap_or(2),
        _ => code,
    }
}
