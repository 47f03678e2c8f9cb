//! The `crankcheck` command line.
//!
//! Arguments are parsed by clap into validated configurations (vehicle, tables, output paths)
//! before any work starts; each subcommand is one module. [`run`] only maps the outcome to the
//! exit code: 0 pass, 1 a plateau outside the band (or no plateau evaluated, or a
//! co-simulation stopped early), 2 an error.
//!
//! | command | writes |
//! |---|---|
//! | `verify LOG.csv [--vehicle V] [--out DIR] [--no-plots]` | `DIR/processed.csv` (`time` + the DVM FMU's outputs), `DIR/report.md`, `DIR/{torques,deviation,signals,residual}.svg`, `DIR/plateau_<k>.svg` per traction plateau; the plateau tables on stdout |
//! | `verify FOLDER [--out DIR]` | the same per `*.csv`, `*.mf4` or `*.mdf` log in `DIR/<log name>/`, logs processed in parallel |
//! | `calibrate COAST.csv [--vehicle V] --out residual.csv [--model line\|piecewise] [--break-rpm N] [--plot]` | `residual.csv` (`speed_rpm,residual_Nm`), `residual.svg` |
//! | `spectrum LOG.csv --signal NAME [--vehicle V] [--out DIR]` | `DIR/spectrum_<NAME>.{csv,svg}` |
//! | `cosim SYSTEM.ssd\|.ssp …` | see `crankcheck_cosim` |
//! | `mdf nominated LOG [--vehicle V]` | the nominated signals as the chain receives them (SI, aligned to one time base), CSV on stdout |
//! | `mdf dump LOG.mf4 [--channel NAME]…` | every numeric channel (or the named ones) of an MDF log on stdout: a `# channel` line (name, group, unit, samples), then `time value invalid` per sample |
//!
//! Logs are CSV or MDF 4 (`.mf4`, `.mdf`, or the MDF identification; see [`mdf`]).
//!
//! The vehicle: `--vehicle FILE` names a `vehicle.toml` (schema in [`vehicle`]). Without it,
//! `vehicle.toml` in the current folder is used, else the demo vehicle
//! `examples/vehicle/vehicle.toml` under the current folder (so the demo runs from the
//! repository root); otherwise it is an error. `spectrum` also runs without a vehicle, on raw
//! columns with a `time` column in seconds.

pub mod calibrate;
pub mod cosim;
pub mod error;
pub mod health;
pub mod input_file;
pub mod log;
pub mod mdf;
pub mod output;
pub mod plot;
pub mod replay;
pub mod spectrum;
pub mod tables;
pub mod units;
pub mod vehicle;
pub mod verify;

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
    Cosim(cosim::CosimCommand),
    /// Inspecting MDF 4 logs.
    #[command(subcommand)]
    Mdf(MdfCommand),
}

#[derive(Debug, Subcommand)]
enum MdfCommand {
    /// Prints channels of an MDF log as read (name, group, unit; time, value, invalid).
    Dump {
        #[arg(value_name = "LOG.mf4")]
        log: PathBuf,
        /// A channel to print (repeatable; default: every numeric channel).
        #[arg(long, value_name = "NAME")]
        channel: Vec<String>,
    },
    /// Prints the nominated signals of a log as the chain receives them (SI units, one time
    /// base), as CSV.
    Nominated {
        #[arg(value_name = "LOG.mf4")]
        log: PathBuf,
        #[command(flatten)]
        vehicle: VehicleArg,
    },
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
    /// The measurement log (CSV with a header row, or MDF 4), or a folder of such logs.
    #[arg(value_name = "LOG.csv")]
    log: PathBuf,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Output folder (default: `<log name>.dvm` in the current folder). For a folder of
    /// logs, one subfolder per log (default base: `<folder name>.dvm`).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Do not draw plots (processed.csv and report.md only).
    #[arg(long)]
    no_plots: bool,
    /// Also write the processed signals as MDF 4 (`processed.mf4`, beside `processed.csv`).
    #[arg(long, value_enum, default_value = "csv")]
    format: ProcessedFormat,
}

/// The formats of `verify`'s processed signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ProcessedFormat {
    Csv,
    Mf4,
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
    /// The model written to the table.
    #[arg(long, value_enum, default_value = "piecewise")]
    model: calibrate::Model,
    /// Break speed of the piecewise model in rpm (default: detected between 1500 and 5000 rpm).
    #[arg(long, value_name = "RPM")]
    break_rpm: Option<f64>,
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
        Command::Mdf(MdfCommand::Dump { log, channel }) => {
            mdf::dump(&log, &channel, &mut std::io::stdout().lock()).map(|()| EXIT_PASS)
        }
        Command::Mdf(MdfCommand::Nominated { log, vehicle }) => resolve_vehicle(vehicle.vehicle)
            .and_then(|path| Ok(vehicle::Vehicle::load(&path)?))
            .and_then(|v| mdf::print_nominated(&log, &v, &mut std::io::stdout().lock()))
            .map(|()| EXIT_PASS),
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

fn load_vehicle(
    given: Option<PathBuf>,
) -> anyhow::Result<(vehicle::Vehicle, crankcheck::chain::Tables)> {
    let path = resolve_vehicle(given)?;
    let vehicle = vehicle::Vehicle::load(&path)?;
    let tables = tables::load(&vehicle.tables)?;
    Ok((vehicle, tables))
}

/// The logs of a `verify` argument: the file itself, or a folder's `*.csv` files (sorted).
fn verify_jobs(log: &Path, out: Option<PathBuf>) -> anyhow::Result<Vec<verify::Job>> {
    use anyhow::Context;
    let default_out = |p: &Path| -> PathBuf {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        PathBuf::from(format!("{stem}.dvm"))
    };
    if log.is_dir() {
        let mut logs: Vec<PathBuf> = std::fs::read_dir(log)
            .with_context(|| format!("{}: cannot list the folder", log.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.is_file()
                    && p.extension().is_some_and(|e| {
                        ["csv", "mf4", "mdf"]
                            .iter()
                            .any(|x| e.eq_ignore_ascii_case(x))
                    })
            })
            .collect();
        logs.sort();
        if logs.is_empty() {
            anyhow::bail!(
                "{}: no *.csv, *.mf4 or *.mdf log in the folder",
                log.display()
            );
        }
        let base = out.unwrap_or_else(|| default_out(log));
        Ok(logs
            .into_iter()
            .map(|p| {
                let stem = p.file_stem().map(|s| s.to_os_string()).unwrap_or_default();
                verify::Job {
                    out: base.join(stem),
                    log: p,
                }
            })
            .collect())
    } else if log.exists() {
        input_file::open(log)?;
        Ok(vec![verify::Job {
            out: out.unwrap_or_else(|| default_out(log)),
            log: log.to_path_buf(),
        }])
    } else {
        anyhow::bail!("{}: no such log file or folder", log.display())
    }
}

fn verify_command(args: VerifyArgs) -> anyhow::Result<i32> {
    let jobs = verify_jobs(&args.log, args.out)?;
    let (vehicle, tables) = load_vehicle(args.vehicle.vehicle)?;
    let config = verify::VerifyConfig {
        jobs,
        vehicle,
        tables,
        plots: !args.no_plots,
    };
    verify::check_jobs(&config)?;
    let results = verify::run(&config);
    if args.format == ProcessedFormat::Mf4 {
        for job in config
            .jobs
            .iter()
            .filter(|j| j.out.join("processed.csv").is_file())
        {
            let csv = job.out.join("processed.csv");
            mdf::csv_to_mf4(&csv, &job.out.join("processed.mf4"), mdf::processed_unit)?;
        }
    }
    let mut code = EXIT_PASS;
    for result in &results {
        print!("{}", result.text);
        for warning in &result.warnings {
            if result.exit_code == EXIT_ERROR {
                eprintln!("crankcheck: error: {warning}");
            } else {
                eprintln!("crankcheck: warning: {warning}");
            }
        }
        code = code.max(result.exit_code);
    }
    if results.len() > 1 {
        let count = |c: i32| results.iter().filter(|r| r.exit_code == c).count();
        println!(
            "{} logs: {} pass, {} fail, {} error",
            results.len(),
            count(EXIT_PASS),
            count(EXIT_FAIL),
            count(EXIT_ERROR)
        );
    }
    Ok(code)
}

fn calibrate_command(args: CalibrateArgs) -> anyhow::Result<i32> {
    if let Some(b) = args.break_rpm
        && !(b.is_finite() && b > 0.0)
    {
        anyhow::bail!("--break-rpm: expected a speed > 0 rpm, found {b}");
    }
    if !args.log.exists() {
        anyhow::bail!("{}: no such log file", args.log.display());
    }
    input_file::open(&args.log)?;
    let (vehicle, tables) = load_vehicle(args.vehicle.vehicle)?;
    calibrate::run(&calibrate::CalibrateConfig {
        log: args.log,
        vehicle,
        tables,
        out: args.out,
        model: args.model,
        break_rpm: args.break_rpm,
        plot: args.plot,
    })
}

fn spectrum_command(args: SpectrumArgs) -> anyhow::Result<i32> {
    if !args.log.exists() {
        anyhow::bail!("{}: no such log file", args.log.display());
    }
    input_file::open(&args.log)?;
    // The vehicle is optional here: without one, only raw columns and a `time` column in s.
    let vehicle = match args.vehicle.vehicle {
        Some(path) => Some(vehicle::Vehicle::load(&path)?),
        None => match resolve_vehicle(None) {
            Ok(path) => Some(vehicle::Vehicle::load(&path)?),
            Err(_) => None,
        },
    };
    spectrum::run(&spectrum::SpectrumConfig {
        log: args.log,
        signal: args.signal,
        vehicle,
        out: args.out.unwrap_or_else(|| PathBuf::from(".")),
    })
}

/// `cosim`; an `--output` ending in `.mf4` is recorded as CSV beside it first (a file this
/// run creates and removes), then written as MDF 4.
fn cosim_command(args: &cosim::CosimCommand) -> anyhow::Result<i32> {
    if mdf::wants_mdf(&args.output) {
        let mut csv_args = args.clone();
        let mut name = args.output.clone().into_os_string();
        name.push(".partial.csv");
        csv_args.output = PathBuf::from(name);
        if csv_args.output.exists() {
            anyhow::bail!(
                "{}: exists; it would be used for the CSV record of {}: remove it or choose \
                 another --output",
                csv_args.output.display(),
                args.output.display()
            );
        }
        let code = cosim_command(&csv_args)?;
        if csv_args.output.is_file() {
            let units = mdf::cosim_units(&args.system);
            let converted = mdf::csv_to_mf4(&csv_args.output, &args.output, |name| {
                units.get(name).cloned().unwrap_or_default()
            });
            std::fs::remove_file(&csv_args.output).ok();
            println!(
                "{} rows written as MDF 4 to {}",
                converted?,
                args.output.display()
            );
        }
        return Ok(code);
    }
    Ok(cosim::command(args))
}
