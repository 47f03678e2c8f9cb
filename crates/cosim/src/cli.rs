//! The `crankcheck cosim` subcommand: arguments and entry point.

use std::path::PathBuf;

/// Coupling algorithm of the master.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Algorithm {
    /// All components step from the outputs of the previous communication point.
    Jacobi,
    /// Components step one after another in connection order, each using the newest outputs.
    GaussSeidel,
}

/// Arguments of `crankcheck cosim`.
#[derive(Debug, Clone, clap::Args)]
pub struct CosimArgs {
    /// System to run: an SSP system description (`.ssd`), an SSP archive (`.ssp`) or a single FMU (`.fmu`).
    pub system: PathBuf,
    /// Stop time in s (default: the system's DefaultExperiment, else the FMU's, else 1 s).
    #[arg(long)]
    pub stop_time: Option<f64>,
    /// Start time in s (default: the DefaultExperiment's, else 0).
    #[arg(long)]
    pub start_time: Option<f64>,
    /// Communication step in s (default: the FMU's DefaultExperiment stepSize, else (stop − start)/500).
    #[arg(long)]
    pub step: Option<f64>,
    /// Coupling algorithm.
    #[arg(long, value_enum, default_value = "jacobi")]
    pub algorithm: Algorithm,
    /// Output CSV file (`time`, then `component.variable` columns, then `status`).
    #[arg(long, short, default_value = "cosim.csv")]
    pub output: PathBuf,
    /// Input CSV files driving component inputs (time first, columns `component.variable`).
    #[arg(long)]
    pub input: Vec<PathBuf>,
    /// Variables to record (`component.variable`); default: every output of every component.
    #[arg(long, num_args = 1.., value_delimiter = ',')]
    pub record: Vec<String>,
    /// Show no progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// How a co-simulation run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct CosimOutcome {
    /// Process exit code: 0 when the run reached the stop time, 1 when an FMU stopped it
    /// with `fmi2Discard` or `fmi2Error` (the CSV then holds the rows up to that point).
    pub exit_code: i32,
    /// Human-readable summary of the run.
    pub summary: String,
}

/// Errors that prevent a run from starting or from writing its results (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// Not yet available.
    #[error("{0}")]
    Unsupported(String),
}

impl CosimError {
    /// Process exit code for this error.
    pub fn exit_code(&self) -> i32 {
        2
    }
}

/// Runs `crankcheck cosim`.
pub fn run(args: &CosimArgs) -> Result<CosimOutcome, CosimError> {
    Err(CosimError::Unsupported(format!(
        "{}: co-simulation is not available in this build yet",
        args.system.display()
    )))
}
