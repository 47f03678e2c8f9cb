//! The `crankcheck` command line (feature `cli`).
//!
//! Arguments are parsed by clap into validated configurations before any work starts; each
//! subcommand is one module. [`main`] only maps the outcome to the exit code: 0 pass (every
//! evaluated plateau inside the band), 1 a plateau failed (or a co-simulation stopped early),
//! 2 an error.
//!
//! The vehicle: `--vehicle FILE` names a `vehicle.toml`. Without it, `vehicle.toml` in the
//! current folder is used, else the demo vehicle `examples/vehicle/vehicle.toml` under the
//! current folder (so the demo runs from the repository root); otherwise it is an error.

pub mod error;
pub mod log;
pub mod plot;
pub mod units;
pub mod vehicle;

use clap::{Args, Parser, Subcommand};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// Exit code: every evaluated plateau inside the band.
pub const EXIT_PASS: i32 = 0;
/// Exit code: at least one evaluated plateau outside the band.
pub const EXIT_FAIL: i32 = 1;
/// Exit code: an error (bad input, unreadable file, …).
pub const EXIT_ERROR: i32 = 2;

#[derive(Debug, Parser)]
#[command(
    name = "crankcheck",
    version,
    about = "Verifies an engine's modeled crankshaft torque from wheel torque sensors (torque DVM).",
    after_help = "Exit codes: 0 pass, 1 a plateau outside the tolerance band, 2 error."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The offline DVM on a measurement log (or every *.csv log of a folder).
    Verify(VerifyArgs),
    /// Fits the residual loss Δ(engine speed) from a coasting log.
    Calibrate(CalibrateArgs),
    /// Amplitude spectrum of one signal, to choose the filter cutoff.
    Spectrum(SpectrumArgs),
    /// Co-simulation of FMUs from an SSP system description.
    Cosim(crankcheck_cosim::cli::CosimArgs),
}

#[derive(Debug, Args)]
struct VehicleArg {
    /// The vehicle: parameters, table files and signal nomination (default: ./vehicle.toml,
    /// else ./examples/vehicle/vehicle.toml).
    #[arg(long, value_name = "vehicle.toml")]
    vehicle: Option<PathBuf>,
}

#[derive(Debug, Args)]
struct VerifyArgs {
    /// The measurement log (CSV with a header row), or a folder of such logs.
    #[arg(value_name = "LOG.csv")]
    log: PathBuf,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Output folder (default: `<log name>.dvm` beside the current folder). For a folder of
    /// logs, one subfolder per log.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Do not draw plots (processed.csv and report.md only).
    #[arg(long)]
    no_plots: bool,
}

#[derive(Debug, Args)]
struct CalibrateArgs {
    /// A coasting log (fuel cut, negative reference torque).
    #[arg(value_name = "COAST.csv")]
    log: PathBuf,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// The residual-loss table to write (`speed_rpm,residual_Nm`).
    #[arg(long, value_name = "residual.csv")]
    out: PathBuf,
    /// Also draw the fit as an SVG beside the table.
    #[arg(long)]
    plot: bool,
}

#[derive(Debug, Args)]
struct SpectrumArgs {
    /// The measurement log.
    #[arg(value_name = "LOG.csv")]
    log: PathBuf,
    /// A nominated signal (`engineSpeed`, `wheelTorqueLeft`, …) or a raw column of the log.
    #[arg(long, value_name = "NAME")]
    signal: String,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Output folder for spectrum_<NAME>.csv and .svg (default: the current folder).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

/// Runs the command line on the process arguments and returns the exit code.
pub fn main() -> i32 {
    run(std::env::args_os())
}

/// Runs the command line on `args` (the first is the program name) and returns the exit code.
pub fn run<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(error) => {
            let code = if error.use_stderr() {
                EXIT_ERROR
            } else {
                EXIT_PASS
            };
            let _ = error.print();
            return code;
        }
    };
    let result = match cli.command {
        Command::Verify(args) => verify_command(args),
        Command::Calibrate(args) => calibrate_command(args),
        Command::Spectrum(args) => spectrum_command(args),
        Command::Cosim(args) => cosim_command(&args),
    };
    match result {
        Ok(code) => code,
        Err(error) => {
            eprintln!("crankcheck: error: {error:#}");
            EXIT_ERROR
        }
    }
}

/// The `vehicle.toml` to use: the given one, else `./vehicle.toml`, else the demo's.
fn resolve_vehicle(given: Option<PathBuf>) -> anyhow::Result<PathBuf> {
    if let Some(path) = given {
        return Ok(path);
    }
    let candidates = [
        PathBuf::from("vehicle.toml"),
        Path::new("examples").join("vehicle").join("vehicle.toml"),
    ];
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .ok_or_else(|| {
            anyhow::anyhow!(
                "no vehicle given: pass --vehicle vehicle.toml (looked for {} and {})",
                candidates[0].display(),
                candidates[1].display()
            )
        })
}

fn verify_command(_args: VerifyArgs) -> anyhow::Result<i32> {
    anyhow::bail!("verify is not available yet")
}

fn calibrate_command(_args: CalibrateArgs) -> anyhow::Result<i32> {
    anyhow::bail!("calibrate is not available yet")
}

fn spectrum_command(_args: SpectrumArgs) -> anyhow::Result<i32> {
    anyhow::bail!("spectrum is not available yet")
}

fn cosim_command(args: &crankcheck_cosim::cli::CosimArgs) -> anyhow::Result<i32> {
    match crankcheck_cosim::cli::run(args) {
        Ok(outcome) => {
            println!("{}", outcome.summary);
            Ok(outcome.exit_code)
        }
        Err(error) => {
            eprintln!("crankcheck: error: {error}");
            Ok(error.exit_code())
        }
    }
}
