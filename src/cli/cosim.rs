//! `crankcheck cosim`: the command line of the co-simulation master (`crankcheck_cosim`).
//!
//! Parses the arguments, draws the progress bar on stderr (FMU messages are printed above
//! it) and maps the outcome to the exit code; the run itself is
//! [`crankcheck_cosim::cli::run_with`].

use std::path::PathBuf;
use std::sync::Arc;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use crankcheck_cosim::cli::{CosimArgs, Hooks};
use crankcheck_cosim::master::{Algorithm, LogRecord, Logger, Observer};

/// Arguments of `crankcheck cosim`.
#[derive(Debug, Clone, clap::Args)]
pub struct CosimCommand {
    /// System to run: an SSP system description (`.ssd`), an SSP archive (`.ssp`) or a single FMU (`.fmu`).
    pub system: PathBuf,
    /// Stop time in s (default: the DefaultExperiment's, else 1 s).
    #[arg(long)]
    pub stop_time: Option<f64>,
    /// Start time in s (default: the DefaultExperiment's, else 0).
    #[arg(long)]
    pub start_time: Option<f64>,
    /// Communication step in s (default: FixedStepMaster stepSize, else the FMUs' DefaultExperiment stepSize, else (stop − start)/500).
    #[arg(long)]
    pub step: Option<f64>,
    /// Coupling algorithm.
    #[arg(long, default_value = "jacobi", value_parser = algorithm_parser())]
    pub algorithm: Algorithm,
    /// Output CSV file (`time`, then `component.variable` columns, then `status`).
    #[arg(long, short, default_value = "cosim.csv")]
    pub output: PathBuf,
    /// Input CSV files driving component inputs (time first, columns `component.variable`).
    #[arg(long)]
    pub input: Vec<PathBuf>,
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
    /// The library's arguments.
    fn to_args(&self) -> CosimArgs {
        CosimArgs {
            system: self.system.clone(),
            stop_time: self.stop_time,
            start_time: self.start_time,
            step: self.step,
            algorithm: self.algorithm,
            output: self.output.clone(),
            input: self.input.clone(),
            record: self.record.clone(),
            quiet: self.quiet,
        }
    }
}

/// The progress bar: hidden until the stepping starts, cleared when it ends.
struct Bar(indicatif::ProgressBar);

impl Bar {
    /// A bar on stderr, or a hidden one.
    fn new(visible: bool) -> Self {
        if !visible {
            return Self(indicatif::ProgressBar::hidden());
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
        Self(bar)
    }

    /// FMU messages on stderr, printed above the bar.
    fn logger(&self) -> Logger {
        let bar = self.0.clone();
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
        self.0.set_length(planned_steps);
    }

    fn progressed(&self, steps_done: u64) {
        self.0.set_position(steps_done);
    }

    fn finished(&self) {
        self.0.finish_and_clear();
    }
}

/// Runs `crankcheck cosim` and returns the exit code: the summary on stdout, an error on
/// stderr.
pub fn command(command: &CosimCommand) -> i32 {
    let bar = Bar::new(!command.quiet);
    let hooks = Hooks {
        observer: &bar,
        logger: Some(bar.logger()),
    };
    match crankcheck_cosim::cli::run_with(&command.to_args(), &hooks) {
        Ok(outcome) => {
            println!("{}", outcome.summary);
            outcome.exit_code
        }
        Err(error) => {
            eprintln!("crankcheck: error: {error}");
            error.exit_code()
        }
    }
}
