//! `cargo xtask demo`: the project's main job — the thesis's test, simulated end to end, with the
//! DVM's accuracy measured against the *true* crankshaft torque.
//!
//! For the nominal system `examples/thesis/thesis.ssd` and its variants (off-nominal car, ECM
//! reading 4 % and 8 % high; see docs/demo.md):
//!
//! 1. the FMUs are packaged (`cargo xtask fmus`) and `crankcheck` is built in release mode;
//! 2. the system description is packed as an SSP archive `<dir>/thesis.ssp`
//!    (`SystemStructure.ssd` with every FMU `source` rewritten to `resources/<name>.fmu`, the
//!    FMUs under `resources/`): what `crankcheck cosim`, `fmpy.ssp` and other SSP tools read;
//! 3. `crankcheck cosim <dir>/thesis.ssp --step 0.005 --algorithm jacobi` records `<dir>/cosim.csv`
//!    (200 Hz, see [`STEP_S`]);
//! 4. `crankcheck calibrate` fits the residual loss from the coast-downs of that log
//!    (`<dir>/residual.csv`, with its plot) using `examples/thesis/vehicle.toml`, the
//!    nomination of the co-simulation's columns;
//! 5. `crankcheck verify` runs the offline DVM on the log with the calibrated residual loss
//!    (`<dir>/vehicle.toml`, results and the thesis-style figures in `<dir>/verify/`);
//! 6. the figures of merit are measured from `verify/processed.csv` and the log's
//!    `engine.trueCrankshaftTorque` (the ground truth, through the same zero-phase filter as the
//!    reference) on the evaluated samples of the plateaus inside each scenario plateau phase
//!    (250, 300, 350 N·m), and written to `<target>/demo/demo.md`.
//!
//! 7. the DVM across the operating range: scenarios 3–7 of the plant (every gear, shifts, an
//!    open converter, WLTC) with the nominal car's calibrated vehicle, the error against the
//!    truth per scenario and car state ([`crate::demo_scenarios`]), reported as measured.
//!
//! `<dir>` is `<target>/demo/` for the nominal car (so its log is `target/demo/cosim.csv`) and
//! `<target>/demo/<variant>/` for the others. The command fails (after writing everything) when
//! a promised figure is not met.

use crate::fmus::target_dir;
use crate::util::{cargo, root, run as run_command};
use anyhow::{Context, Result, bail};
use crankcheck::compare::{self, CompareSettings};
use crankcheck::params::ChainParameters;
use crankcheck::signal::filter::butter_lowpass;
use crankcheck_plant::driver::SCENARIO_1_TIMELINE;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// Communication step of the demo runs [s]: 200 Hz, so that the hold of the coupled torque over
/// a step (an average lag of h/2 between engine and driveline) stays small against the 30 ms CAN
/// delay the DVM estimates (at 10 ms the estimate is 25.4 ms, at 5 ms 27.9 ms).
pub const STEP_S: f64 = 0.005;

/// The CAN delay the systems set (`ecm.canDelay`) [s]. What the ECM's signal shows against
/// the truth differs from it: the ECM models the engine's torque build-up with its own time
/// constant (`ecm.modelTimeConstant`), so in transients its signal leads by the difference.
pub const CAN_DELAY_S: f64 = 0.03;

/// A detected plateau counts for a scenario plateau when its mean true torque is within this
/// share of the requested level [1].
const PLATEAU_LEVEL_TOLERANCE: f64 = 0.02;

/// Nominal car: |mean error| against the truth per plateau [1]. The DVM's tables are what the
/// rig measured from the car (with its bias and noise) and it takes the final drive's
/// efficiency as constant, so against this car's truth it is a few tenths of a per cent off.
const NOMINAL_MEAN_LIMIT: f64 = 0.01;
/// Nominal car: RMS error against the truth per plateau [1].
const NOMINAL_RMS_LIMIT: f64 = 0.015;
/// Off-nominal car: |mean error| against the truth per plateau, after calibration [1].
const OFFNOMINAL_MEAN_LIMIT: f64 = 0.02;
/// Faulty ECM: the reading the DVM must report, ± this [1] (the DVM's own error against the
/// truth is in its reading).
const ECM_READING_TOLERANCE: f64 = 0.01;
/// The DVM's delay estimate must be within this of the delay the ECM's signal has against the
/// truth [s].
const DELAY_TOLERANCE_S: f64 = 0.005;

/// What a variant must show.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Promise {
    /// |mean| ≤ 1 %, RMS ≤ 1.5 % against the truth, and the verdict is pass (the ECM as
    /// shipped reads +2 % and ±3 N·m off, inside ±5 %, at least ±5 N·m, at every plateau).
    Nominal,
    /// |mean| ≤ 2 % against the truth.
    OffNominal,
    /// The ECM is reported reading this much high (± 1 %), and the verdict is pass.
    EcmHighPasses(f64),
    /// The verdict is fail (exit 1).
    EcmHighFails,
}

/// One example system of `examples/thesis/`.
#[derive(Debug, Clone, Copy)]
struct Variant {
    /// Folder under `target/demo/` (empty: `target/demo/` itself).
    dir: &'static str,
    ssd: &'static str,
    title: &'static str,
    promise: Promise,
}

const VARIANTS: [Variant; 4] = [
    Variant {
        dir: "",
        ssd: "thesis.ssd",
        title: "nominal car",
        promise: Promise::Nominal,
    },
    Variant {
        dir: "offnominal",
        ssd: "thesis_offnominal.ssd",
        title: "off-nominal car (losses +25 %, inertias +10 %, accessory 5 N·m)",
        promise: Promise::OffNominal,
    },
    Variant {
        dir: "ecm_plus4",
        ssd: "thesis_ecm_plus4.ssd",
        title: "ECM reading 4 % high",
        promise: Promise::EcmHighPasses(0.04),
    },
    Variant {
        dir: "ecm_plus8",
        ssd: "thesis_ecm_plus8.ssd",
        title: "ECM reading 8 % high",
        promise: Promise::EcmHighFails,
    },
];

pub fn run() -> Result<()> {
    let root = root();
    crate::fmus::run()?;
    let mut build = cargo();
    build.args(["build", "--release", "--locked", "--bin", "crankcheck"]);
    run_command(build)?;
    let target = target_dir();
    let binary = target.join("release").join("crankcheck");
    let fmu_dir = target.join("fmus");
    let demo = target.join("demo");
    let examples = root.join("examples").join("thesis");

    let mut results = Vec::new();
    for variant in &VARIANTS {
        let dir = if variant.dir.is_empty() {
            demo.clone()
        } else {
            demo.join(variant.dir)
        };
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        eprintln!("xtask: demo: {} ({})", variant.title, variant.ssd);
        let result = run_variant(&binary, &examples, &fmu_dir, &dir, variant)?;
        results.push((*variant, dir, result));
    }

    let (mut text, all_met) = report(&results, &demo);
    text.push('\n');
    text.push_str(&crate::demo_scenarios::run(
        &binary,
        &examples,
        &fmu_dir,
        &demo,
        &demo.join("vehicle.toml"),
    )?);
    let report_path = demo.join("demo.md");
    std::fs::write(&report_path, &text)
        .with_context(|| format!("writing {}", report_path.display()))?;
    println!("{}", summary_table(&results));
    eprintln!("xtask: demo report in {}", report_path.display());
    if !all_met {
        bail!(
            "the demo does not meet every promised figure (see {})",
            report_path.display()
        );
    }
    Ok(())
}

/// The measured figures of one variant.
#[derive(Debug, Clone)]
struct VariantResult {
    /// Exit code of `crankcheck verify` (0 pass, 1 fail).
    verify_exit: i32,
    delay_s: Option<f64>,
    /// The delay of the ECM's signal against the true crankshaft torque, estimated the way
    /// `crankcheck verify` estimates it against the DVM's torque [s].
    true_delay_s: Option<f64>,
    plateaus: Vec<PhaseFigures>,
    /// Calibrated residual loss at 800, 2900, 3100, 5500 rpm [N·m].
    residual_nm: [f64; 4],
}

/// Figures of merit on one scenario plateau phase.
#[derive(Debug, Clone, Copy)]
struct PhaseFigures {
    /// The requested level [N·m].
    level_nm: f64,
    /// Evaluated samples inside detected plateaus of the phase.
    samples: usize,
    /// Mean filtered true crankshaft torque [N·m].
    truth_nm: f64,
    /// mean(crank − truth) / mean(truth) [1].
    mean_vs_truth: f64,
    /// RMS(crank − truth) / mean(truth) [1].
    rms_vs_truth: f64,
    /// mean(crank − reference) [N·m].
    mean_vs_reference_nm: f64,
    /// RMS(crank − reference) [N·m].
    rms_vs_reference_nm: f64,
    /// The ECM's reading as the DVM reports it: (mean ref − mean crank) / mean crank [1].
    ecm_reported: f64,
    /// The ECM's true reading: (mean ref − mean truth) / mean truth [1].
    ecm_true: f64,
    /// Whether the DVM's reading of the ECM is within the chain's band (±5 %, at least
    /// ±5 N·m), taken about the processed torque.
    within_tolerance: bool,
}

fn run_variant(
    binary: &Path,
    examples: &Path,
    fmu_dir: &Path,
    dir: &Path,
    variant: &Variant,
) -> Result<VariantResult> {
    let ssp = dir.join("thesis.ssp");
    pack_ssp(&examples.join(variant.ssd), fmu_dir, &ssp)?;
    let log = dir.join("cosim.csv");
    cosim(binary, &ssp, STEP_S, &log)?;

    let nomination = examples.join("vehicle.toml");
    let residual = dir.join("residual.csv");
    let mut calibrate = Command::new(binary);
    calibrate
        .arg("calibrate")
        .arg(&log)
        .arg("--vehicle")
        .arg(&nomination)
        .arg("--out")
        .arg(&residual)
        .arg("--plot");
    run_command(calibrate)?;

    let vehicle = dir.join("vehicle.toml");
    write_calibrated_vehicle(&nomination, &residual, &vehicle)?;
    let out = dir.join("verify");
    let mut verify = Command::new(binary);
    verify
        .arg("verify")
        .arg(&log)
        .arg("--vehicle")
        .arg(&vehicle)
        .arg("--out")
        .arg(&out);
    let shown = format!("{verify:?}");
    eprintln!("xtask: running {shown}");
    let output = verify
        .output()
        .with_context(|| format!("could not start {shown}"))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    print!("{stdout}");
    eprint!("{}", String::from_utf8_lossy(&output.stderr));
    let verify_exit = match output.status.code() {
        Some(code @ (0 | 1)) => code,
        _ => bail!("{shown} failed with {}", output.status),
    };
    let delay_s = reported_delay_s(&stdout);

    let (plateaus, true_delay_s) = measure(&log, &out.join("processed.csv"))?;
    let residual_nm = residual_at(&residual, [800.0, 2900.0, 3100.0, 5500.0])?;
    Ok(VariantResult {
        verify_exit,
        delay_s,
        true_delay_s,
        plateaus,
        residual_nm,
    })
}

/// `crankcheck cosim ssp --step step_s --algorithm jacobi --output log --quiet`.
pub(crate) fn cosim(binary: &Path, ssp: &Path, step_s: f64, log: &Path) -> Result<()> {
    let mut cosim = Command::new(binary);
    cosim
        .arg("cosim")
        .arg(ssp)
        .args(["--step", &step_s.to_string(), "--algorithm", "jacobi"])
        .arg("--output")
        .arg(log)
        .arg("--quiet");
    run_command(cosim)
}

/// The true crankshaft torque of a log sampled at `time`, through the chain's zero-phase
/// filter (as the DVM filters the reference); returns it with the sample rate.
pub(crate) fn filtered_truth(time: &[f64], truth_nm: &[f64]) -> Result<(Vec<f64>, f64)> {
    let params = ChainParameters::default();
    let rate_hz = (time.len() - 1) as f64 / (time[time.len() - 1] - time[0]);
    let sos = butter_lowpass(params.filter.order, params.filter.cutoff_hz, rate_hz)?;
    Ok((sos.filtfilt(truth_nm)?, rate_hz))
}

/// Packs `ssd` and the FMUs it names (by file name, from `fmu_dir`) as an SSP archive.
pub(crate) fn pack_ssp(ssd: &Path, fmu_dir: &Path, out: &Path) -> Result<()> {
    let text =
        std::fs::read_to_string(ssd).with_context(|| format!("reading {}", ssd.display()))?;
    let mut packed = String::with_capacity(text.len());
    let mut fmus: Vec<String> = Vec::new();
    let mut rest = text.as_str();
    const KEY: &str = " source=\"";
    while let Some(at) = rest.find(KEY) {
        let (head, tail) = rest.split_at(at + KEY.len());
        packed.push_str(head);
        let end = tail
            .find('"')
            .with_context(|| format!("{}: unterminated source attribute", ssd.display()))?;
        let source = &tail[..end];
        let name = source.rsplit('/').next().unwrap_or(source).to_owned();
        if !name.ends_with(".fmu") {
            bail!("{}: source \"{source}\" is not an .fmu file", ssd.display());
        }
        packed.push_str("resources/");
        packed.push_str(&name);
        if !fmus.contains(&name) {
            fmus.push(name);
        }
        rest = &tail[end..];
    }
    packed.push_str(rest);
    fmus.sort();

    let file = std::fs::File::create(out).with_context(|| format!("creating {}", out.display()))?;
    let mut zip = ZipWriter::new(file);
    let base = SimpleFileOptions::default()
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    zip.start_file(
        "SystemStructure.ssd",
        base.compression_method(CompressionMethod::Deflated),
    )?;
    zip.write_all(packed.as_bytes())?;
    zip.add_directory("resources/", base.unix_permissions(0o755))?;
    for name in &fmus {
        let path = fmu_dir.join(name);
        let bytes = std::fs::read(&path).with_context(|| {
            format!(
                "{}: reading {} (run `cargo xtask fmus`)",
                ssd.display(),
                path.display()
            )
        })?;
        zip.start_file(
            format!("resources/{name}"),
            base.compression_method(CompressionMethod::Stored),
        )?;
        zip.write_all(&bytes)?;
    }
    zip.finish()?;
    Ok(())
}

/// Writes a copy of the nomination `vehicle.toml` whose table paths are absolute and whose
/// residual-loss table is `residual`.
fn write_calibrated_vehicle(nomination: &Path, residual: &Path, out: &Path) -> Result<()> {
    let text = std::fs::read_to_string(nomination)
        .with_context(|| format!("reading {}", nomination.display()))?;
    let base = nomination.parent().unwrap_or(Path::new("."));
    let mut in_tables = false;
    let mut written = String::with_capacity(text.len());
    let mut replaced = false;
    for line in text.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with('[') {
            in_tables = trimmed == "[tables]";
        }
        let table = in_tables
            .then(|| trimmed.split_once('='))
            .flatten()
            .map(|(k, v)| (k.trim(), v.trim().trim_matches('"')));
        match table {
            Some((key, value)) if !key.starts_with('#') && !value.is_empty() => {
                let path = if key == "residual_loss" {
                    replaced = true;
                    residual.to_path_buf()
                } else {
                    base.join(value)
                };
                let path = path.canonicalize().unwrap_or(path);
                let shown = path.to_string_lossy().replace('\\', "/");
                writeln!(written, "{key} = \"{shown}\"")?;
            }
            _ => writeln!(written, "{line}")?,
        }
    }
    if !replaced {
        bail!(
            "{}: no residual_loss entry in [tables]",
            nomination.display()
        );
    }
    std::fs::write(out, written).with_context(|| format!("writing {}", out.display()))?;
    Ok(())
}

/// The named numeric columns of a CSV file (`true`/`false` read as 1/0).
pub(crate) fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let mut reader =
        csv::Reader::from_path(path).with_context(|| format!("opening {}", path.display()))?;
    let header = reader
        .headers()
        .with_context(|| format!("{}: header", path.display()))?
        .clone();
    let mut index = Vec::with_capacity(names.len());
    for name in names {
        let k = header
            .iter()
            .position(|h| h == *name)
            .with_context(|| format!("{}: no column `{name}`", path.display()))?;
        index.push(k);
    }
    let mut columns = vec![Vec::new(); names.len()];
    for (row, record) in reader.records().enumerate() {
        let record = record.with_context(|| format!("{}: row {}", path.display(), row + 2))?;
        for (c, &k) in index.iter().enumerate() {
            let cell = record.get(k).unwrap_or("").trim();
            let value = match cell {
                "true" => 1.0,
                "false" => 0.0,
                _ => cell.parse::<f64>().with_context(|| {
                    format!(
                        "{}:{}: column `{}`: `{cell}` is not a number",
                        path.display(),
                        row + 2,
                        names[c]
                    )
                })?,
            };
            columns[c].push(value);
        }
    }
    Ok(columns)
}

/// The calibrated residual loss at the given engine speeds [rpm] (linear interpolation).
fn residual_at(path: &Path, speeds_rpm: [f64; 4]) -> Result<[f64; 4]> {
    let columns = read_columns(path, &["speed_rpm", "residual_Nm"])?;
    let (x, y) = (&columns[0], &columns[1]);
    if x.is_empty() {
        bail!("{}: no rows", path.display());
    }
    Ok(speeds_rpm.map(|s| {
        let k = x.partition_point(|&v| v <= s);
        if k == 0 {
            y[0]
        } else if k >= x.len() {
            y[x.len() - 1]
        } else {
            let w = (s - x[k - 1]) / (x[k] - x[k - 1]);
            y[k - 1] + w * (y[k] - y[k - 1])
        }
    }))
}

/// The delay of the reference as `crankcheck verify` reports it ("delay of the reference: 27.9
/// ms …"); `None` when it says it was not estimated or found it at the search limit.
fn reported_delay_s(stdout: &str) -> Option<f64> {
    let line = stdout
        .lines()
        .find(|l| l.starts_with("delay of the reference: "))?;
    if line.contains("at the search limit") {
        return None;
    }
    let value = line
        .trim_start_matches("delay of the reference: ")
        .split_whitespace()
        .next()?;
    value.parse::<f64>().ok().map(|ms| ms / 1000.0)
}

/// The delay of `reference` against `truth` as `crankcheck verify` estimates it against its
/// torque: first differences on the longest evaluated stretch, lags up to 0.5 s.
fn true_delay_s(valid: &[bool], truth: &[f64], reference: &[f64], rate_hz: f64) -> Option<f64> {
    let best = crankcheck::signal::delay::longest_run(valid.len(), |k| valid[k])?;
    let differences = |x: &[f64]| x.windows(2).map(|w| w[1] - w[0]).collect::<Vec<f64>>();
    let estimate = crankcheck::signal::delay::estimate_delay(
        &differences(&reference[best.clone()]),
        &differences(&truth[best]),
        rate_hz,
        0.5,
    )
    .ok()?;
    (!estimate.at_lag_limit).then_some(estimate.delay_s)
}

/// The per-phase figures of one run, and the delay of the ECM's signal against the truth.
fn measure(log: &Path, processed: &Path) -> Result<(Vec<PhaseFigures>, Option<f64>)> {
    let cosim = read_columns(log, &["time", "engine.trueCrankshaftTorque"])?;
    let columns = read_columns(
        processed,
        &[
            "time",
            "crankshaftTorque",
            "referenceTorqueFiltered",
            "evaluationValid",
        ],
    )?;
    let (time, crank, reference) = (&columns[0], &columns[1], &columns[2]);
    let valid: Vec<bool> = columns[3].iter().map(|&v| v != 0.0).collect();
    if cosim[0].len() != time.len() || cosim[0].iter().zip(time).any(|(a, b)| (a - b).abs() > 1e-9)
    {
        bail!(
            "{} and {} do not have the same time column",
            log.display(),
            processed.display()
        );
    }
    let params = ChainParameters::default();
    let (truth, rate_hz) = filtered_truth(time, &cosim[1])?;

    let delay = true_delay_s(&valid, &truth, reference, rate_hz);
    let settings = CompareSettings::for_parameters(&params);
    let comparison = compare::compare(time, crank, reference, &valid, &settings)?;
    let mut figures = Vec::new();
    for (k, phase) in SCENARIO_1_TIMELINE.iter().enumerate() {
        if !phase.label.contains("plateau") {
            continue;
        }
        let end_s = SCENARIO_1_TIMELINE
            .get(k + 1)
            .map_or(f64::INFINITY, |p| p.start_s);
        // The detected plateaus, cut to the phase, at which the engine delivers the requested
        // level (within the plateau rule's ±2 %): not the full-load-limited start of a sweep.
        let mut chosen: Vec<usize> = Vec::new();
        for p in &comparison.plateaus {
            let p = &p.plateau;
            let samples: Vec<usize> = (p.start_index..=p.end_index)
                .filter(|&i| valid[i] && time[i] >= phase.start_s && time[i] < end_s)
                .collect();
            if samples.is_empty() {
                continue;
            }
            let level_nm = samples.iter().map(|&i| truth[i]).sum::<f64>() / samples.len() as f64;
            if (level_nm - phase.torque_nm).abs() <= PLATEAU_LEVEL_TOLERANCE * phase.torque_nm {
                chosen.extend(samples);
            }
        }
        let n = chosen.len() as f64;
        let mean = |v: &dyn Fn(usize) -> f64| chosen.iter().map(|&i| v(i)).sum::<f64>() / n;
        let truth_nm = mean(&|i| truth[i]);
        let crank_nm = mean(&|i| crank[i]);
        let reference_nm = mean(&|i| reference[i]);
        let rms = |v: &dyn Fn(usize) -> f64| mean(&|i| v(i) * v(i)).sqrt();
        figures.push(PhaseFigures {
            level_nm: phase.torque_nm,
            samples: chosen.len(),
            truth_nm,
            mean_vs_truth: (crank_nm - truth_nm) / truth_nm,
            rms_vs_truth: rms(&|i| crank[i] - truth[i]) / truth_nm,
            mean_vs_reference_nm: crank_nm - reference_nm,
            rms_vs_reference_nm: rms(&|i| crank[i] - reference[i]),
            ecm_reported: (reference_nm - crank_nm) / crank_nm,
            within_tolerance: (reference_nm - crank_nm).abs() <= params.band_nm(crank_nm),
            ecm_true: (reference_nm - truth_nm) / truth_nm,
        });
    }
    Ok((figures, delay))
}

/// One promised figure and whether it is met.
struct Check {
    what: String,
    measured: String,
    met: bool,
}

fn checks(variant: &Variant, result: &VariantResult) -> Vec<Check> {
    let mut out = Vec::new();
    let pct = |x: f64| format!("{:+.2} %", 100.0 * x);
    match (result.delay_s, result.true_delay_s) {
        (Some(d), Some(truth)) => out.push(Check {
            what: format!(
                "CAN delay within ±{:.0} ms of what the truth shows ({:.1} ms; ecm.canDelay {:.0} ms)",
                1000.0 * DELAY_TOLERANCE_S,
                1000.0 * truth,
                1000.0 * CAN_DELAY_S
            ),
            measured: format!("{:.1} ms", 1000.0 * d),
            met: (d - truth).abs() <= DELAY_TOLERANCE_S,
        }),
        _ => out.push(Check {
            what: "CAN delay estimated (by the DVM and against the truth)".to_string(),
            measured: "not estimated".to_string(),
            met: false,
        }),
    }
    if result.plateaus.len() != 3 || result.plateaus.iter().any(|p| p.samples == 0) {
        out.push(Check {
            what: "every plateau (250, 300, 350 N·m) evaluated".to_string(),
            measured: format!(
                "{:?} samples",
                result
                    .plateaus
                    .iter()
                    .map(|p| p.samples)
                    .collect::<Vec<_>>()
            ),
            met: false,
        });
    }
    for p in &result.plateaus {
        let level = p.level_nm;
        match variant.promise {
            Promise::Nominal => {
                out.push(Check {
                    what: format!(
                        "{level:.0} N·m: mean error vs truth within ±{:.0} %",
                        100.0 * NOMINAL_MEAN_LIMIT
                    ),
                    measured: pct(p.mean_vs_truth),
                    met: p.mean_vs_truth.abs() <= NOMINAL_MEAN_LIMIT,
                });
                out.push(Check {
                    what: format!(
                        "{level:.0} N·m: RMS error vs truth ≤ {:.1} %",
                        100.0 * NOMINAL_RMS_LIMIT
                    ),
                    measured: format!("{:.2} %", 100.0 * p.rms_vs_truth),
                    met: p.rms_vs_truth <= NOMINAL_RMS_LIMIT,
                });
            }
            Promise::OffNominal => out.push(Check {
                what: format!("{level:.0} N·m: mean error vs truth within ±2 %"),
                measured: pct(p.mean_vs_truth),
                met: p.mean_vs_truth.abs() <= OFFNOMINAL_MEAN_LIMIT,
            }),
            Promise::EcmHighPasses(high) => out.push(Check {
                what: format!(
                    "{level:.0} N·m: ECM reported {:.0} % ± {:.1} % high",
                    100.0 * high,
                    100.0 * ECM_READING_TOLERANCE
                ),
                measured: pct(p.ecm_reported),
                met: (p.ecm_reported - high).abs() <= ECM_READING_TOLERANCE,
            }),
            Promise::EcmHighFails => {}
        }
    }
    match variant.promise {
        Promise::Nominal | Promise::EcmHighPasses(_) => out.push(Check {
            what: "verify passes (exit 0)".to_string(),
            measured: format!("exit {}", result.verify_exit),
            met: result.verify_exit == 0,
        }),
        Promise::EcmHighFails => out.push(Check {
            what: "verify fails (exit 1)".to_string(),
            measured: format!("exit {}", result.verify_exit),
            met: result.verify_exit == 1,
        }),
        Promise::OffNominal => {}
    }
    out
}

fn summary_table(results: &[(Variant, PathBuf, VariantResult)]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| system | level N·m | mean vs truth | RMS vs truth | mean vs ECM N·m | ECM reads (DVM) | ECM reads (truth) | delay ms | level within the band |"
    );
    let _ = writeln!(s, "|:--|--:|--:|--:|--:|--:|--:|--:|:--|");
    for (variant, _, r) in results {
        for p in &r.plateaus {
            let _ = writeln!(
                s,
                "| {} | {:.0} | {:+.2} % | {:.2} % | {:+.2} | {:+.2} % | {:+.2} % | {} | {} |",
                variant.ssd,
                p.level_nm,
                100.0 * p.mean_vs_truth,
                100.0 * p.rms_vs_truth,
                p.mean_vs_reference_nm,
                100.0 * p.ecm_reported,
                100.0 * p.ecm_true,
                r.delay_s
                    .map_or("—".to_string(), |d| format!("{:.1}", 1000.0 * d)),
                if p.within_tolerance { "pass" } else { "FAIL" }
            );
        }
    }
    // The verdict of `verify` covers every plateau it finds, not only the three levels.
    let verdicts: Vec<String> = results
        .iter()
        .map(|(variant, _, r)| {
            let verdict = if r.verify_exit == 0 { "pass" } else { "FAIL" };
            format!("{} {verdict} (exit {})", variant.ssd, r.verify_exit)
        })
        .collect();
    let _ = writeln!(
        s,
        "\n`crankcheck verify` judges every plateau it finds in the log, the cruise plateaus \
         between the levels too; its verdict on the whole log: {}.",
        verdicts.join(", ")
    );
    s
}

fn report(results: &[(Variant, PathBuf, VariantResult)], demo: &Path) -> (String, bool) {
    let mut md = String::new();
    let mut all_met = true;
    let _ = writeln!(md, "# The thesis test, simulated end to end\n");
    let _ = writeln!(
        md,
        "Each system of `examples/thesis/` ran under `crankcheck cosim` (Jacobi, step {STEP_S} s); \
         the residual loss was calibrated from its coast-downs (`crankcheck calibrate`) and the \
         recorded log verified offline (`crankcheck verify`). Errors against the truth compare \
         the processed crankshaft torque with `engine.trueCrankshaftTorque` through the same \
         zero-phase filter as the reference, on the evaluated samples of the detected plateaus \
         of each scenario plateau phase. \"ECM reads\" is (reference − processed) / processed as \
         the DVM reports it, and (reference − truth) / truth as it really is.\n"
    );
    let _ = writeln!(md, "{}", summary_table(results));
    let _ = writeln!(md, "## Promised figures\n");
    let _ = writeln!(md, "| system | figure | measured | |\n|:--|:--|--:|:--|");
    for (variant, _, r) in results {
        for c in checks(variant, r) {
            all_met &= c.met;
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} |",
                variant.ssd,
                c.what,
                c.measured,
                if c.met { "met" } else { "**NOT met**" }
            );
        }
    }
    let _ = writeln!(md, "\n## Systems\n");
    for (variant, dir, r) in results {
        let rel = dir.strip_prefix(demo).unwrap_or(dir);
        let prefix = if rel.as_os_str().is_empty() {
            String::new()
        } else {
            format!("{}/", rel.display())
        };
        let _ = writeln!(md, "### {} (`{}`)\n", variant.title, variant.ssd);
        let _ = writeln!(
            md,
            "- log `{prefix}cosim.csv`, SSP archive `{prefix}thesis.ssp`\n\
             - calibrated residual loss `{prefix}residual.csv`: {:+.2} N·m at 800 rpm, \
             {:+.2} / {:+.2} N·m either side of 3000 rpm, {:+.2} N·m at 5500 rpm\n\
             - verification report `{prefix}verify/report.md` (figures `torques.svg`, \
             `deviation.svg`, `signals.svg`, `residual.svg`, `plateau_*.svg`): {}\n",
            r.residual_nm[0],
            r.residual_nm[1],
            r.residual_nm[2],
            r.residual_nm[3],
            if r.verify_exit == 0 { "PASS" } else { "FAIL" }
        );
        let _ = writeln!(
            md,
            "| level N·m | samples | truth N·m | mean vs truth | RMS vs truth | mean vs ECM N·m | RMS vs ECM N·m |\n|--:|--:|--:|--:|--:|--:|--:|"
        );
        for p in &r.plateaus {
            let _ = writeln!(
                md,
                "| {:.0} | {} | {:.1} | {:+.2} % | {:.2} % | {:+.2} | {:.2} |",
                p.level_nm,
                p.samples,
                p.truth_nm,
                100.0 * p.mean_vs_truth,
                100.0 * p.rms_vs_truth,
                p.mean_vs_reference_nm,
                p.rms_vs_reference_nm
            );
        }
        let _ = writeln!(md);
    }
    (md, all_met)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("xtask-demo-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn delay_is_read_from_the_verify_output() {
        let out = "log.csv: 10 samples\ndelay of the reference: 27.9 ms (5.57 samples, correlation 0.9997)\n";
        let delay = reported_delay_s(out).unwrap();
        assert!((delay - 0.0279).abs() < 1e-15, "{delay}");
        let limit = "delay of the reference: 500.0 ms (50.00 samples, correlation 0.1, at the search limit)";
        assert_eq!(reported_delay_s(limit), None);
        assert_eq!(
            reported_delay_s("delay not estimated: no evaluated samples"),
            None
        );
    }

    #[test]
    fn packed_ssd_names_the_fmus_under_resources() {
        let dir = scratch("pack");
        std::fs::write(dir.join("A.fmu"), b"a").unwrap();
        std::fs::write(dir.join("B.fmu"), b"b").unwrap();
        let ssd = dir.join("s.ssd");
        std::fs::write(
            &ssd,
            r#"<x><c source="../../target/fmus/A.fmu"/><c source="B.fmu"/><c source="../A.fmu"/></x>"#,
        )
        .unwrap();
        let ssp = dir.join("s.ssp");
        pack_ssp(&ssd, &dir, &ssp).unwrap();
        let mut archive = zip::ZipArchive::new(std::fs::File::open(&ssp).unwrap()).unwrap();
        let mut names: Vec<String> = (0..archive.len())
            .map(|i| archive.by_index(i).unwrap().name().unwrap().into_owned())
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "SystemStructure.ssd",
                "resources/",
                "resources/A.fmu",
                "resources/B.fmu"
            ]
        );
        let mut text = String::new();
        std::io::Read::read_to_string(
            &mut archive.by_name("SystemStructure.ssd").unwrap(),
            &mut text,
        )
        .unwrap();
        assert_eq!(
            text,
            r#"<x><c source="resources/A.fmu"/><c source="resources/B.fmu"/><c source="resources/A.fmu"/></x>"#
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn calibrated_vehicle_points_at_the_fitted_residual() {
        let dir = scratch("vehicle");
        let nomination = dir.join("vehicle.toml");
        std::fs::write(
            &nomination,
            "[tables]\ngearbox_loss = \"g.csv\"\nresidual_loss = \"r.csv\"\n\n[signals]\ntime = { column = \"time\", unit = \"s\" }\n",
        )
        .unwrap();
        let out = dir.join("out.toml");
        write_calibrated_vehicle(&nomination, Path::new("/fit/residual.csv"), &out).unwrap();
        let text = std::fs::read_to_string(&out).unwrap();
        let gearbox = dir.join("g.csv");
        assert!(
            text.contains(&format!("gearbox_loss = \"{}\"", gearbox.display())),
            "{text}"
        );
        assert!(
            text.contains("residual_loss = \"/fit/residual.csv\""),
            "{text}"
        );
        assert!(
            text.contains("time = { column = \"time\", unit = \"s\" }"),
            "{text}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn residual_is_interpolated_and_clamped() {
        let dir = scratch("residual");
        let path = dir.join("r.csv");
        std::fs::write(&path, "speed_rpm,residual_Nm\n1000,-2\n3000,2\n").unwrap();
        // 800 rpm clamps to −2; 2000 rpm is halfway: 0; 2900: −2 + 4·0.95 = 1.8; 5500 clamps to 2.
        let values = residual_at(&path, [800.0, 2000.0, 2900.0, 5500.0]).unwrap();
        let expected = [-2.0, 0.0, 1.8, 2.0];
        for (v, e) in values.iter().zip(expected) {
            assert!((v - e).abs() < 1e-12, "{values:?}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
