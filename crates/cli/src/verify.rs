//! `crankcheck verify`: the offline DVM on one log (or a folder of logs).
//!
//! Order of work, so that no error loses a result already computed: read and check the log;
//! run the chain (zero-phase filtering, central differences); write `processed.csv`; estimate
//! the delay of the reference; evaluate the plateaus unaligned and aligned; print the plateau
//! table; draw the figures (a failed figure is reported, not fatal); write `report.md`.
//!
//! Before anything is written, [`check_jobs`] refuses outputs that would overwrite an input
//! and batch outputs that differ only in case; before the chain runs, a loss table lacking a
//! gear of the log or the gate's gear and a log with a logger gap are refused.
//!
//! The band is `max(tolerance·|τ_ref|, toleranceAbsolute)`. Samples with an invalid (not
//! finite) input are never evaluated; samples with clamped table lookups are counted per
//! plateau and not judged unless `comparison.include_clamped`. A log whose wheel torque
//! channel is dead ([`super::health`]) is *not evaluable* (exit 2), never an ECM fault.
//!
//! The verdict (exit code) is taken on the *unaligned* comparison — the reference as the
//! gearbox control receives it; the aligned comparison (reference advanced by the estimated
//! delay) is reported beside it to show how much of the deviation is delay.

use super::health::LogHealth;
use super::log::{NominatedLog, read_nominated};
use super::output::{ProcessedWriter, format_table};
use super::plot::{self, Panel, Series, Style, colors};
use super::units::{k_to_degc, rad_s_to_rpm};
use super::vehicle::{Input, Vehicle};
use super::{EXIT_ERROR, EXIT_FAIL, EXIT_PASS};
use anyhow::{Context, Result};
use crankcheck::chain::{
    ChainOutputs, FilterMode, OfflineError, RawSample, Tables, run_offline_with,
};
use crankcheck::compare::{self as cmp, CompareSettings, Comparison, PlateauReport, Verdict};
use crankcheck::params::format_number as fmt_number;
use crankcheck::signal::delay::{advance, estimate_delay};
use crankcheck::stages::conditioning;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The largest delay searched for between reference and processed torque \[s\].
pub const MAX_DELAY_S: f64 = 0.5;

/// Zoom figures are drawn for at most this many traction plateaus.
pub const MAX_PLATEAU_FIGURES: usize = 8;

/// Time shown before and after a plateau in its zoom figure \[s\].
pub const PLATEAU_MARGIN_S: f64 = 2.0;

/// One log to verify: where it is and where its results go.
#[derive(Debug, Clone)]
pub struct Job {
    pub log: PathBuf,
    pub out: PathBuf,
}

/// A validated `verify` configuration.
#[derive(Debug, Clone)]
pub struct VerifyConfig {
    pub jobs: Vec<Job>,
    pub vehicle: Vehicle,
    pub tables: Tables,
    pub plots: bool,
}

/// The result of one log: the text to print and the exit code it earns.
#[derive(Debug)]
pub struct JobResult {
    pub log: PathBuf,
    pub text: String,
    pub warnings: Vec<String>,
    pub exit_code: i32,
}

/// The fixed file names `verify` writes into a log's output folder (plus `plateau_<k>.svg`).
pub const OUTPUT_FILES: [&str; 6] = [
    "processed.csv",
    "report.md",
    "torques.svg",
    "deviation.svg",
    "signals.svg",
    "residual.svg",
];

/// Whether `name` is one of the files `verify` writes into an output folder.
fn is_output_name(name: &str) -> bool {
    let lower = name.to_lowercase();
    OUTPUT_FILES.contains(&lower.as_str())
        || lower
            .strip_prefix("plateau_")
            .and_then(|rest| rest.strip_suffix(".svg"))
            .is_some_and(|k| !k.is_empty() && k.bytes().all(|b| b.is_ascii_digit()))
}

/// Whether two existing paths are the same file (same device and inode on Unix; the same
/// canonical path elsewhere). A path that does not exist is no file.
fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (a.canonicalize(), b.canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// Checks the jobs before anything is written: no output of a job may be one of the files
/// it reads (the log, `vehicle.toml`, the tables), no log may lie in its own output folder
/// under an output's name, and the output folders of a batch must differ case-insensitively
/// (on a case-insensitive file system `a.csv` and `a.CSV` would share one folder).
pub fn check_jobs(config: &VerifyConfig) -> Result<()> {
    let v = &config.vehicle;
    let tables = [
        &v.tables.gearbox_loss,
        &v.tables.oil_pump_loss,
        &v.tables.converter,
        &v.tables.residual_loss,
    ];
    for job in &config.jobs {
        let inputs: Vec<&Path> = [job.log.as_path(), v.path.as_path()]
            .into_iter()
            .chain(tables.iter().map(|p| p.as_path()))
            .collect();
        let mut outputs: Vec<PathBuf> = OUTPUT_FILES.iter().map(|f| job.out.join(f)).collect();
        if let Ok(entries) = std::fs::read_dir(&job.out) {
            outputs.extend(
                entries
                    .filter_map(|e| e.ok())
                    .filter(|e| is_output_name(&e.file_name().to_string_lossy()))
                    .map(|e| e.path()),
            );
        }
        for output in &outputs {
            if let Some(input) = inputs.iter().find(|input| same_file(input, output)) {
                anyhow::bail!(
                    "{}: refusing to write {}: it is the same file as the input {}",
                    job.log.display(),
                    output.display(),
                    input.display()
                );
            }
        }
        let name = job
            .log
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let in_out = match (job.log.parent(), job.out.canonicalize()) {
            (Some(parent), Ok(out)) => {
                let parent = if parent.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    parent
                };
                parent.canonicalize().is_ok_and(|p| p == out)
            }
            _ => false,
        };
        if in_out && is_output_name(&name) {
            anyhow::bail!(
                "{}: the log lies in its output folder {} under the name of an output `verify` \
                 writes there; choose another --out",
                job.log.display(),
                job.out.display()
            );
        }
    }
    let mut seen: Vec<(String, &Job)> = Vec::new();
    for job in &config.jobs {
        let key = job.out.to_string_lossy().to_lowercase();
        if let Some((_, other)) = seen.iter().find(|(k, _)| *k == key) {
            anyhow::bail!(
                "{} and {} would both write to {} (output folders must differ ignoring case); \
                 rename one of the logs",
                other.log.display(),
                job.log.display(),
                job.out.display()
            );
        }
        seen.push((key, job));
    }
    Ok(())
}

/// Runs every job (in parallel when there are several) and returns their results in order;
/// a progress bar over the logs of a batch (on stderr, hidden when it is not a terminal).
pub fn run(config: &VerifyConfig) -> Vec<JobResult> {
    use rayon::prelude::*;
    let progress = if config.jobs.len() > 1 {
        let bar = indicatif::ProgressBar::new(config.jobs.len() as u64);
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("verify {wide_bar} {pos}/{len} logs")
        {
            bar.set_style(style);
        }
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let results = config
        .jobs
        .par_iter()
        .map(|job| {
            let result = match verify_one(config, job) {
                Ok(result) => result,
                Err(error) => JobResult {
                    log: job.log.clone(),
                    text: String::new(),
                    warnings: vec![format!("{error:#}")],
                    exit_code: EXIT_ERROR,
                },
            };
            progress.inc(1);
            result
        })
        .collect();
    progress.finish_and_clear();
    results
}

/// Verifies one log: reads and checks it, streams the chain into `processed.csv`, estimates
/// the delay of the reference, compares unaligned and aligned, then prints, draws and writes
/// the report — in that order, so that no error loses a result already written.
fn verify_one(config: &VerifyConfig, job: &Job) -> Result<JobResult> {
    let vehicle = &config.vehicle;
    let log = read_nominated(&job.log, vehicle)?;
    let (params, offsets) = log.parameters(vehicle)?;
    let params = &params;
    let mut warnings = log.warnings.clone();
    check_gears(&log)?;
    check_table_gears(&log, params, &config.tables, vehicle)?;
    check_steps(&log, params)?;
    let health = LogHealth::of(log.time_s(), |input| log.get(input), vehicle);
    warnings.extend(
        health
            .warnings(vehicle)
            .into_iter()
            .map(|w| format!("{}: {w}", job.log.display())),
    );
    let kept = stream_chain(config, job, &log, params)?;

    let step = log.mean_step_s();
    let crank = &kept.crank[..];
    let reference = &kept.reference[..];
    // A log with a dead channel is not judged at all: no sample takes part.
    let none_valid;
    let valid = if health.not_evaluable.is_some() {
        none_valid = vec![false; kept.valid.len()];
        &none_valid[..]
    } else {
        &kept.valid[..]
    };
    let delay = reference_delay(valid, crank, reference, step);
    let aligned_reference = match &delay {
        Ok(d) => advance(reference, d.delay_samples),
        Err(message) => {
            warnings.push(format!("{}: {message}", job.log.display()));
            reference.to_vec()
        }
    };
    let settings = CompareSettings::for_parameters(params);
    let (unaligned, aligned, aligned_deviation) = compare_both(
        config,
        job,
        &log,
        &kept,
        valid,
        aligned_reference,
        &settings,
    )?;

    let exit_code = match (&health.not_evaluable, unaligned.verdict) {
        (Some(_), _) => EXIT_ERROR,
        (None, Verdict::Pass) => EXIT_PASS,
        (None, Verdict::Fail | Verdict::NothingEvaluated) => EXIT_FAIL,
    };
    let judged = Judged {
        job,
        log: &log,
        params,
        health: &health,
        delay: &delay,
        unaligned: &unaligned,
        aligned: &aligned,
    };
    warnings.extend(verdict_warning(&judged, &settings));
    warnings.extend(clamped_warnings(&judged, vehicle, valid, &kept.clamped));
    let flags = TableFlags {
        clamped: &kept.clamped,
        fallback: &kept.fallback,
    };
    let text = terminal_text(&judged, offsets, valid, flags)?;
    let figures = if config.plots {
        draw_figures(config, &judged, &kept, &aligned_deviation, &mut warnings)
    } else {
        Vec::new()
    };

    let report = report_markdown(
        vehicle, params, offsets, job, &log, &delay, &unaligned, &aligned, &figures, &warnings,
        &health, flags,
    );
    let report_path = job.out.join("report.md");
    std::fs::write(&report_path, report)
        .with_context(|| format!("{}: cannot write", report_path.display()))?;

    Ok(JobResult {
        log: job.log.clone(),
        text,
        warnings,
        exit_code,
    })
}

/// One log's judged results, borrowed by the steps that turn them into warnings, the
/// terminal text and the figures.
struct Judged<'a> {
    job: &'a Job,
    log: &'a NominatedLog,
    params: &'a crankcheck::params::ChainParameters,
    health: &'a LogHealth,
    delay: &'a Result<crankcheck::signal::delay::DelayEstimate, String>,
    unaligned: &'a Comparison,
    aligned: &'a Comparison,
}

/// Runs the chain over the log and streams its outputs: each sample's row goes to
/// `processed.csv` as it is computed, and only the columns the comparison (and the figures)
/// need are kept. The folder and the file are created with the first sample, so a chain that
/// cannot run leaves nothing behind.
fn stream_chain(
    config: &VerifyConfig,
    job: &Job,
    log: &NominatedLog,
    params: &crankcheck::params::ChainParameters,
) -> Result<Kept> {
    let processed = job.out.join("processed.csv");
    let time = log.time_s();
    let mut kept = Kept::with_capacity(log.len(), config.plots);
    let mut writer = None;
    let run = run_offline_with(
        params,
        &config.tables,
        log.len(),
        |k| sample_at(log, k),
        FilterMode::ZeroPhase,
        |k, o| -> Result<()> {
            let w = match &mut writer {
                Some(w) => w,
                None => {
                    std::fs::create_dir_all(&job.out).with_context(|| {
                        format!("{}: cannot create the folder", job.out.display())
                    })?;
                    writer.insert(ProcessedWriter::create(&processed)?)
                }
            };
            w.write_row(time[k], o)?;
            kept.push(o);
            Ok(())
        },
    );
    match run {
        Ok(()) => {}
        Err(OfflineError::Chain(e)) => {
            return Err(anyhow::Error::new(e))
                .with_context(|| format!("{}: the chain cannot run", job.log.display()));
        }
        Err(OfflineError::Sink(e)) => return Err(e),
    }
    if let Some(w) = writer {
        w.finish()?;
    }
    Ok(kept)
}

/// Delay of the reference, on the longest evaluated stretch with finite values, or the
/// message saying why it is not estimated. The first differences are correlated, not the
/// torques: the timing lies in the transients, and a slowly varying model error of the
/// reference (a gain that holds only in fired operation, a step at the VVT point) would
/// otherwise pull the correlation peak.
fn reference_delay(
    valid: &[bool],
    crank: &[f64],
    reference: &[f64],
    step_s: f64,
) -> Result<crankcheck::signal::delay::DelayEstimate, String> {
    let stretch = longest_run(valid, crank, reference);
    let differences = |x: &[f64]| x.windows(2).map(|w| w[1] - w[0]).collect::<Vec<f64>>();
    match &stretch {
        Some(range) => estimate_delay(
            &differences(&reference[range.clone()]),
            &differences(&crank[range.clone()]),
            1.0 / step_s,
            MAX_DELAY_S,
        )
        .map_err(|e| format!("delay not estimated: {e}")),
        None => Err("delay not estimated: no evaluated samples".to_string()),
    }
}

/// Compares the processed torque with the reference as logged and as advanced by the delay;
/// returns both comparisons and, when figures are drawn, the aligned deviations. Beyond the
/// plateaus only the aligned deviations are used (by a figure): the other per-sample results
/// are dropped as soon as they are made. Clamped samples are counted per plateau and, unless
/// the vehicle includes them, not judged.
fn compare_both(
    config: &VerifyConfig,
    job: &Job,
    log: &NominatedLog,
    kept: &Kept,
    valid: &[bool],
    aligned_reference: Vec<f64>,
    settings: &CompareSettings,
) -> Result<(Comparison, Comparison, Vec<f64>)> {
    let time = log.time_s();
    let crank = &kept.crank[..];
    let excluded: &[bool] = if config.vehicle.include_clamped {
        &[]
    } else {
        &kept.clamped
    };
    let mut unaligned =
        cmp::compare_excluding(time, crank, &kept.reference, valid, excluded, settings)
            .with_context(|| format!("{}: comparison", job.log.display()))?;
    unaligned.samples = Vec::new();
    unaligned.usable = Vec::new();
    let mut aligned =
        cmp::compare_excluding(time, crank, &aligned_reference, valid, excluded, settings)
            .with_context(|| format!("{}: aligned comparison", job.log.display()))?;
    drop(aligned_reference);
    aligned.usable = Vec::new();
    let aligned_deviation: Vec<f64> = if config.plots {
        aligned.samples.iter().map(|a| a.deviation_nm).collect()
    } else {
        Vec::new()
    };
    aligned.samples = Vec::new();
    Ok((unaligned, aligned, aligned_deviation))
}

/// The warning that nothing is verified, when the log is not evaluable or no plateau was
/// evaluated (with the gate and plateau rules that found none).
fn verdict_warning(judged: &Judged<'_>, settings: &CompareSettings) -> Option<String> {
    let (job, params) = (judged.job, judged.params);
    if let Some(reason) = &judged.health.not_evaluable {
        Some(format!(
            "{}: not evaluable, nothing is verified: {reason}",
            job.log.display()
        ))
    } else if judged.unaligned.verdict == Verdict::NothingEvaluated {
        Some(format!(
            "{}: no plateau was evaluated, nothing is verified (gate: gear {}, lock-up closed, \
             oil ≥ {:.1} °C; plateau: reference within ±{:.0} %, at least ±{:.1} N·m, for ≥ {} s)",
            job.log.display(),
            params.gate.gear,
            k_to_degc(params.gate.min_oil_temperature_k),
            100.0 * settings.plateau.level_tolerance,
            settings.plateau.level_floor_nm,
            settings.plateau.min_duration_s
        ))
    } else {
        None
    }
}

/// The warnings about clamped table lookups: how many evaluated samples have one (and
/// whether they are judged), and how many plateaus are not judged because all of theirs do.
fn clamped_warnings(
    judged: &Judged<'_>,
    vehicle: &Vehicle,
    valid: &[bool],
    clamped: &[bool],
) -> Vec<String> {
    let job = judged.job;
    let mut warnings = Vec::new();
    let clamped_evaluated = (0..valid.len()).filter(|&k| valid[k] && clamped[k]).count();
    if clamped_evaluated > 0 {
        warnings.push(format!(
            "{}: {clamped_evaluated} evaluated samples have clamped table lookups (outside a \
             table's axes, or a gear a loss table lacks){}",
            job.log.display(),
            if vehicle.include_clamped {
                "; judged, as comparison.include_clamped is set"
            } else {
                "; not judged (comparison.include_clamped = true judges them)"
            }
        ));
    }
    if judged.unaligned.excluded_plateaus > 0 {
        warnings.push(format!(
            "{}: {} plateaus not judged: every sample of each is clamped",
            job.log.display(),
            judged.unaligned.excluded_plateaus
        ));
    }
    warnings
}

/// The text printed to the terminal: the log's size and rate, invalid inputs, auto-zero
/// offsets, the delay, both plateau tables and the verdict line.
fn terminal_text(
    judged: &Judged<'_>,
    offsets: Option<(f64, f64)>,
    valid: &[bool],
    flags: TableFlags<'_>,
) -> Result<String> {
    let Judged {
        job,
        log,
        params,
        health,
        delay,
        unaligned,
        aligned,
    } = *judged;
    let time = log.time_s();
    let step = log.mean_step_s();
    let mut text = String::new();
    let evaluated = valid.iter().filter(|v| **v).count();
    writeln!(
        text,
        "{}: {} samples, {:.1} s at {:.1} Hz, {} evaluated",
        job.log.display(),
        log.len(),
        time[time.len() - 1] - time[0],
        1.0 / step,
        evaluated
    )?;
    if health.invalid_samples > 0 {
        writeln!(
            text,
            "invalid inputs (not finite, held, never evaluated): {} samples ({})",
            health.invalid_samples,
            health.invalid_counts()
        )?;
    }
    if let Some((left, right)) = offsets {
        writeln!(
            text,
            "auto-zero: wheel sensor offsets {left:+.2} N·m (left), {right:+.2} N·m (right)"
        )?;
    }
    match delay {
        Ok(d) => writeln!(
            text,
            "delay of the reference: {:.1} ms ({:.2} samples, correlation {:.4}{})",
            1000.0 * d.delay_s,
            d.delay_samples,
            d.correlation,
            if d.at_lag_limit {
                ", at the search limit"
            } else {
                ""
            }
        )?,
        Err(message) => writeln!(text, "{message}")?,
    }
    writeln!(text, "\nplateaus, unaligned (verdict):")?;
    text.push_str(&plateau_table(&unaligned.plateaus, flags, false));
    writeln!(
        text,
        "\nplateaus, reference advanced by the estimated delay:"
    )?;
    text.push_str(&plateau_table(&aligned.plateaus, flags, false));
    match &health.not_evaluable {
        Some(reason) => writeln!(
            text,
            "\nNOT EVALUABLE: {reason}; results in {}",
            job.out.display()
        )?,
        None => writeln!(
            text,
            "\n{}: {} of {} plateaus outside {} (aligned: {}, {} of {}); results in {}",
            verdict_word(unaligned.verdict),
            unaligned.plateaus.iter().filter(|r| !r.passed).count(),
            unaligned.plateaus.len(),
            band_text(params),
            verdict_word(aligned.verdict),
            aligned.plateaus.iter().filter(|r| !r.passed).count(),
            aligned.plateaus.len(),
            job.out.display()
        )?,
    }
    Ok(text)
}

/// Draws the four overview figures, then one zoom per traction plateau (like the thesis's
/// Figures 21–26); returns the (file, caption) of each figure drawn. A failed figure is
/// added to the warnings and the rest goes on.
fn draw_figures(
    config: &VerifyConfig,
    judged: &Judged<'_>,
    kept: &Kept,
    aligned_deviation: &[f64],
    warnings: &mut Vec<String>,
) -> Vec<(String, String)> {
    let Judged {
        job, log, params, ..
    } = *judged;
    let time = log.time_s();
    let mut figures: Vec<(String, String)> = Vec::new();
    let n = log.len();
    let raw_sum: Vec<f64> = log
        .get(Input::WheelTorqueLeft)
        .iter()
        .zip(log.get(Input::WheelTorqueRight))
        .map(|(&l, &r)| conditioning::wheel_sum(&params.wheel, l, r))
        .collect();
    type Draw<'a> = Box<dyn Fn(&Path) -> Result<(), plot::PlotError> + 'a>;
    let figure_list: [(&str, &str, Draw); 4] = [
        (
            "torques.svg",
            "Processed crankshaft torque and its variants against the reference",
            Box::new(|path| torques_figure(path, time, kept.view(0..n), &raw_sum, log)),
        ),
        (
            "deviation.svg",
            "Deviation from the reference with the tolerance band",
            Box::new(|path| {
                deviation_figure(path, time, kept.view(0..n), aligned_deviation, params)
            }),
        ),
        (
            "signals.svg",
            "Speeds, engine acceleration and oil temperature",
            Box::new(|path| signals_figure(path, time, kept.view(0..n), log)),
        ),
        (
            "residual.svg",
            "Residual loss Δ over engine speed",
            Box::new(|path| residual_figure(path, &config.tables)),
        ),
    ];
    for (file, caption, draw) in figure_list {
        match draw(&job.out.join(file)) {
            Ok(()) => figures.push((file.to_string(), caption.to_string())),
            Err(error) => warnings.push(error.to_string()),
        }
    }
    let traction = judged
        .unaligned
        .plateaus
        .iter()
        .enumerate()
        .filter(|(_, r)| r.plateau.level_nm > 0.0)
        .take(MAX_PLATEAU_FIGURES);
    for (k, r) in traction {
        let p = &r.plateau;
        let first = time.partition_point(|&t| t < p.start_s - PLATEAU_MARGIN_S);
        let last = time.partition_point(|&t| t <= p.end_s + PLATEAU_MARGIN_S);
        let file = format!("plateau_{}.svg", k + 1);
        let caption = format!(
            "Plateau {} at {:.0} N·m ({:.1}–{:.1} s)",
            k + 1,
            p.level_nm,
            p.start_s,
            p.end_s
        );
        match plateau_figure(
            &job.out.join(&file),
            &time[first..last],
            kept.view(first..last),
            params,
            &caption,
        ) {
            Ok(()) => figures.push((file, caption)),
            Err(error) => warnings.push(error.to_string()),
        }
    }
    figures
}

/// The chain's raw samples from a nominated log ([`check_gears`], then [`sample_at`] for
/// every row).
pub(crate) fn raw_samples(log: &NominatedLog) -> Result<Vec<RawSample>> {
    check_gears(log)?;
    Ok((0..log.len()).map(|k| sample_at(log, k)).collect())
}

/// A finite gear must be an integer: the first one that is not is refused with its line.
fn check_gears(log: &NominatedLog) -> Result<()> {
    for (k, &g) in log.get(Input::Gear).iter().enumerate() {
        if g.is_finite() && !(g.fract() == 0.0 && g.abs() <= 100.0) {
            anyhow::bail!(
                "{}:{}: gear `{g}` is not an integer gear number",
                log.path.display(),
                log.first_data_line + k as u64
            );
        }
    }
    Ok(())
}

/// A time step longer than this many median steps is a logger gap \[1\].
pub const MAX_GAP_STEPS: f64 = 5.0;

/// The time base must suit the chain: no logger gap (a step longer than [`MAX_GAP_STEPS`]
/// median steps: the filter and the delay estimate assume one continuous recording, so the
/// log must be split at the gap), and a median step whose Nyquist frequency lies above the
/// filter's cutoff (a time column in ms declared as s fails here). Both errors name the line
/// and the times.
pub(crate) fn check_steps(
    log: &NominatedLog,
    params: &crankcheck::params::ChainParameters,
) -> Result<()> {
    let time = log.time_s();
    if time.len() < 2 {
        return Ok(());
    }
    let mut steps: Vec<f64> = time.windows(2).map(|w| w[1] - w[0]).collect();
    let (k, largest) =
        steps
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |best, (k, h)| {
                if h > best.1 { (k, h) } else { best }
            });
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let line = log.first_data_line + k as u64 + 1;
    if largest > MAX_GAP_STEPS * median {
        anyhow::bail!(
            "{}:{line}: a logger gap of {} s from {} s to {} s ({:.0} median steps of {} s); \
             verify and calibrate need one continuous recording: split the log at this line",
            log.path.display(),
            fmt_number(largest),
            fmt_number(time[k]),
            fmt_number(time[k + 1]),
            largest / median,
            fmt_number(median)
        );
    }
    let nyquist_hz = 0.5 / median;
    let cutoff_hz = params.filter.cutoff_hz;
    if cutoff_hz >= nyquist_hz {
        anyhow::bail!(
            "{}: the median time step is {} s ({} Hz), whose Nyquist frequency {} Hz is not \
             above the filter cutoff {} Hz (filter.cutoff_frequency_Hz); is the time column's \
             unit right (ms declared as s)?",
            log.path.display(),
            fmt_number(median),
            fmt_number(1.0 / median),
            fmt_number(nyquist_hz),
            fmt_number(cutoff_hz)
        );
    }
    Ok(())
}

/// Every gear the chain walks through must be in both loss tables: the gate's gear and
/// every gear of the log that has a ratio. A missing one is refused with the table file, the
/// gear and (for a gear of the log) the line where it first appears; the chain would
/// otherwise take that loss as 0 on every such sample.
fn check_table_gears(
    log: &NominatedLog,
    params: &crankcheck::params::ChainParameters,
    tables: &Tables,
    vehicle: &Vehicle,
) -> Result<()> {
    let mut needed: Vec<(i32, Option<u64>)> = vec![(params.gate.gear, None)];
    for (k, &g) in log.get(Input::Gear).iter().enumerate() {
        // Gears are integers here (`check_gears`).
        if !g.is_finite() {
            continue;
        }
        let gear = g as i32;
        if params.gear_ratio(gear).is_some() && !needed.iter().any(|(n, _)| *n == gear) {
            needed.push((gear, Some(log.first_data_line + k as u64)));
        }
    }
    for (map, path) in [
        (&tables.gearbox_loss, &vehicle.tables.gearbox_loss),
        (&tables.oil_pump_loss, &vehicle.tables.oil_pump_loss),
    ] {
        let gears: Vec<i32> = map.gears().collect();
        for (gear, line) in &needed {
            if gears.contains(gear) {
                continue;
            }
            let why = match line {
                None => format!("the gate's gear (gate.gear in {})", vehicle.path.display()),
                Some(line) => format!("engaged in {}:{line}", log.path.display()),
            };
            anyhow::bail!(
                "{}: no rows for gear {gear}, {why}; the table holds gears {:?}",
                path.display(),
                gears
            );
        }
    }
    Ok(())
}

/// Row `k` of a nominated log (gears checked by [`check_gears`]) as the chain's raw sample. A
/// missing (non-finite) gear or lock-up flag, as in the stop row of a co-simulation log,
/// counts as neutral and open (not evaluated; the chain holds the last finite values of the
/// others).
fn sample_at(log: &NominatedLog, k: usize) -> RawSample {
    let g = log.get(Input::Gear)[k];
    let lockup = log.get(Input::LockupClosed)[k];
    RawSample {
        time_s: log.time_s()[k],
        wheel_torque_left_nm: log.get(Input::WheelTorqueLeft)[k],
        wheel_torque_right_nm: log.get(Input::WheelTorqueRight)[k],
        engine_speed_rad_s: log.get(Input::EngineSpeed)[k],
        turbine_speed_rad_s: log.get(Input::TurbineSpeed)[k],
        gearbox_output_speed_rad_s: log.get(Input::GearboxOutputSpeed)[k],
        gear: if g.is_finite() { g as i32 } else { 0 },
        oil_temperature_k: log.get(Input::OilTemperature)[k],
        lockup_closed: lockup.is_finite() && lockup != 0.0,
        reference_torque_nm: log.get(Input::ReferenceTorque)[k],
    }
}

/// The per-sample outputs `verify` keeps once their `processed.csv` row is written: the
/// comparison's columns always, the figures' only when figures are drawn.
struct Kept {
    crank: Vec<f64>,
    reference: Vec<f64>,
    valid: Vec<bool>,
    /// `tableClamped`: a lookup was clamped or a loss table lacked the gear.
    clamped: Vec<bool>,
    /// A loss inversion (stage 4 or 7) used the bracketed fallback.
    fallback: Vec<bool>,
    /// Whether the figures' columns below are filled.
    figures: bool,
    variants: [Vec<f64>; 4],
    wheel_sum: Vec<f64>,
    speeds: [Vec<f64>; 3],
    accelerations: [Vec<f64>; 2],
}

impl Kept {
    fn with_capacity(n: usize, figures: bool) -> Self {
        let m = if figures { n } else { 0 };
        let column = || Vec::with_capacity(m);
        Self {
            crank: Vec::with_capacity(n),
            reference: Vec::with_capacity(n),
            valid: Vec::with_capacity(n),
            clamped: Vec::with_capacity(n),
            fallback: Vec::with_capacity(n),
            figures,
            variants: std::array::from_fn(|_| column()),
            wheel_sum: column(),
            speeds: std::array::from_fn(|_| column()),
            accelerations: std::array::from_fn(|_| column()),
        }
    }

    fn push(&mut self, o: &ChainOutputs) {
        self.crank.push(o.stages.crankshaft_torque_nm);
        self.reference.push(o.reference_filtered_nm);
        self.valid.push(o.evaluation_valid);
        self.clamped.push(o.stages.table_clamped);
        self.fallback
            .push(o.stages.gearbox_loss_fallback || o.stages.oil_pump_loss_fallback);
        if self.figures {
            for (c, &v) in self.variants.iter_mut().zip(&o.stages.variants_nm) {
                c.push(v);
            }
            self.wheel_sum.push(o.stages.wheel_sum_nm);
            let x = &o.inputs;
            for (c, v) in self.speeds.iter_mut().zip([
                x.engine_speed_rad_s,
                x.turbine_speed_rad_s,
                x.output_speed_rad_s,
            ]) {
                c.push(v);
            }
            for (c, v) in self
                .accelerations
                .iter_mut()
                .zip([x.engine_acceleration_rad_s2, x.turbine_acceleration_rad_s2])
            {
                c.push(v);
            }
        }
    }

    /// The samples `range` for the figures (kept only when figures are drawn).
    fn view(&self, range: std::ops::Range<usize>) -> KeptView<'_> {
        debug_assert!(self.figures);
        KeptView { kept: self, range }
    }
}

/// Samples of [`Kept`] for a figure.
#[derive(Clone)]
struct KeptView<'a> {
    kept: &'a Kept,
    range: std::ops::Range<usize>,
}

/// One sample of a [`KeptView`], under the names of [`ChainOutputs`]' fields.
struct KeptRow {
    variants_nm: [f64; 4],
    reference_filtered_nm: f64,
    deviation_nm: f64,
    evaluation_valid: bool,
    wheel_sum_nm: f64,
    engine_speed_rad_s: f64,
    turbine_speed_rad_s: f64,
    output_speed_rad_s: f64,
    engine_acceleration_rad_s2: f64,
    turbine_acceleration_rad_s2: f64,
}

impl KeptView<'_> {
    fn rows(&self) -> impl Iterator<Item = KeptRow> + '_ {
        let k = self.kept;
        self.range.clone().map(move |i| KeptRow {
            variants_nm: std::array::from_fn(|j| k.variants[j][i]),
            reference_filtered_nm: k.reference[i],
            // As the chain computes `deviation` (stage 11).
            deviation_nm: k.crank[i] - k.reference[i],
            evaluation_valid: k.valid[i],
            wheel_sum_nm: k.wheel_sum[i],
            engine_speed_rad_s: k.speeds[0][i],
            turbine_speed_rad_s: k.speeds[1][i],
            output_speed_rad_s: k.speeds[2][i],
            engine_acceleration_rad_s2: k.accelerations[0][i],
            turbine_acceleration_rad_s2: k.accelerations[1][i],
        })
    }
}

/// The longest run of samples that are evaluated and finite in both signals.
fn longest_run(valid: &[bool], a: &[f64], b: &[f64]) -> Option<std::ops::Range<usize>> {
    crankcheck::signal::delay::longest_run(valid.len(), |k| {
        valid[k] && a[k].is_finite() && b[k].is_finite()
    })
}

const PLATEAU_HEADER: [&str; 11] = [
    "#",
    "level N·m",
    "start s",
    "duration s",
    "mean dev N·m",
    "RMS dev N·m",
    "max abs dev N·m",
    "inside band",
    "clamped",
    "fallback",
    "result",
];

/// Per sample: table lookup clamped, loss inversion by the bracketed fallback (for the
/// counts of the plateau table).
#[derive(Clone, Copy)]
struct TableFlags<'a> {
    clamped: &'a [bool],
    fallback: &'a [bool],
}

impl TableFlags<'_> {
    /// `(clamped, fallback)` sample counts over `range`.
    fn counts(&self, range: std::ops::RangeInclusive<usize>) -> (usize, usize) {
        let count = |flags: &[bool]| {
            flags
                .get(range.clone())
                .map_or(0, |f| f.iter().filter(|x| **x).count())
        };
        (count(self.clamped), count(self.fallback))
    }
}

/// The band in words: `±5.0 % of the reference, at least ±5.0 N·m`.
fn band_text(params: &crankcheck::params::ChainParameters) -> String {
    format!(
        "±{:.1} % of the reference, at least ±{:.1} N·m",
        100.0 * params.tolerance,
        params.tolerance_absolute_nm
    )
}

fn verdict_word(verdict: Verdict) -> &'static str {
    match verdict {
        Verdict::Pass => "PASS",
        Verdict::Fail => "FAIL",
        Verdict::NothingEvaluated => "NO PLATEAU",
    }
}

fn plateau_table(rows: &[PlateauReport], flags: TableFlags<'_>, markdown: bool) -> String {
    if rows.is_empty() {
        return "(no plateau)\n".to_string();
    }
    let cells: Vec<Vec<String>> = rows
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let (p, s) = (&r.plateau, &r.stats);
            let (clamped, fallback) = flags.counts(p.start_index..=p.end_index);
            let clamped = if r.excluded_samples > 0 {
                format!("{clamped} (not judged)")
            } else {
                clamped.to_string()
            };
            vec![
                format!("{}", k + 1),
                format!("{:.1}", p.level_nm),
                format!("{:.2}", p.start_s),
                format!("{:.2}", p.duration_s()),
                format!("{:+.2}", s.mean_deviation_nm),
                format!("{:.2}", s.rms_deviation_nm),
                format!("{:.2}", s.max_abs_deviation_nm),
                format!("{:.1} %", 100.0 * s.share_within_tolerance),
                clamped,
                fallback.to_string(),
                if r.passed { "pass" } else { "FAIL" }.to_string(),
            ]
        })
        .collect();
    format_table(&PLATEAU_HEADER, &cells, markdown)
}

fn column(outputs: &KeptView<'_>, f: impl Fn(&KeptRow) -> f64) -> Vec<f64> {
    outputs.rows().map(|o| f(&o)).collect()
}

const VARIANT_NAMES: [&str; 4] = [
    "[1] no engine inertia, no residual",
    "[2] no engine inertia, residual",
    "[3] engine inertia, no residual",
    "[4] engine inertia and residual",
];

/// The thesis's colours for the variants: `[1]` yellow, `[2]` cyan, `[3]` blue, `[4]` green.
const VARIANT_COLORS: [plotters::style::RGBColor; 4] =
    [colors::YELLOW, colors::CYAN, colors::BLUE, colors::GREEN];

fn torques_figure(
    path: &Path,
    time: &[f64],
    outputs: KeptView<'_>,
    raw_sum: &[f64],
    log: &NominatedLog,
) -> Result<(), plot::PlotError> {
    let mut top = Vec::new();
    for k in 0..4 {
        top.push(Series::line(
            VARIANT_NAMES[k],
            time,
            column(&outputs, move |o| o.variants_nm[k]),
            VARIANT_COLORS[k],
        ));
    }
    top.push(Series::line(
        "reference (filtered)",
        time,
        column(&outputs, |o| o.reference_filtered_nm),
        colors::BLACK,
    ));
    top.push(
        Series::line(
            "gear × 100",
            time,
            log.get(Input::Gear).iter().map(|g| 100.0 * g).collect(),
            colors::GREY,
        )
        .with_style(Style::Limit),
    );
    let bottom = vec![
        Series::line("wheel torque sum, raw", time, raw_sum.to_vec(), colors::RED)
            .with_style(Style::Limit),
        Series::line(
            "torque.wheelSum (filtered)",
            time,
            column(&outputs, |o| o.wheel_sum_nm),
            colors::BLACK,
        ),
    ];
    plot::figure(
        path,
        "time [s]",
        &[
            Panel {
                title: "Crankshaft torque: processed variants and ECM reference".to_string(),
                y_label: "torque [N·m]".to_string(),
                series: top,
            },
            Panel {
                title: "Wheel torque sum τ_w = s_L·τ_L + s_R·τ_R".to_string(),
                y_label: "torque [N·m]".to_string(),
                series: bottom,
            },
        ],
    )
}

fn deviation_figure(
    path: &Path,
    time: &[f64],
    outputs: KeptView<'_>,
    aligned_deviation: &[f64],
    params: &crankcheck::params::ChainParameters,
) -> Result<(), plot::PlotError> {
    // Only evaluated samples are drawn (the rest is NaN, which breaks the lines).
    let gated = |o: &KeptRow, v: f64| if o.evaluation_valid { v } else { f64::NAN };
    let mut series = vec![
        Series::line(
            &format!("upper band ({})", band_text(params)),
            time,
            column(&outputs, move |o| {
                gated(o, params.band_nm(o.reference_filtered_nm))
            }),
            colors::RED,
        ),
        Series::line(
            "lower band",
            time,
            column(&outputs, move |o| {
                gated(o, -params.band_nm(o.reference_filtered_nm))
            }),
            colors::RED,
        ),
    ];
    for k in 0..4 {
        series.push(Series::line(
            VARIANT_NAMES[k],
            time,
            column(&outputs, move |o| {
                gated(o, o.variants_nm[k] - o.reference_filtered_nm)
            }),
            VARIANT_COLORS[k],
        ));
    }
    let aligned: Vec<f64> = outputs
        .rows()
        .zip(aligned_deviation)
        .map(|(o, &d)| gated(&o, d))
        .collect();
    let second = vec![
        Series::line(
            "crankshaftTorque − reference",
            time,
            column(&outputs, move |o| gated(o, o.deviation_nm)),
            colors::BLUE,
        ),
        Series::line(
            "crankshaftTorque − reference advanced by the delay",
            time,
            aligned,
            colors::MAGENTA,
        ),
    ];
    plot::figure(
        path,
        "time [s]",
        &[
            Panel {
                title: "Deviation of the variants from the reference (evaluated samples)"
                    .to_string(),
                y_label: "deviation [N·m]".to_string(),
                series,
            },
            Panel {
                title: "Deviation, unaligned and aligned".to_string(),
                y_label: "deviation [N·m]".to_string(),
                series: second,
            },
        ],
    )
}

fn plateau_figure(
    path: &Path,
    time: &[f64],
    outputs: KeptView<'_>,
    params: &crankcheck::params::ChainParameters,
    caption: &str,
) -> Result<(), plot::PlotError> {
    let mut torques = Vec::new();
    let mut deviations = vec![
        Series::line(
            &format!("band ({})", band_text(params)),
            time,
            column(&outputs, move |o| params.band_nm(o.reference_filtered_nm)),
            colors::RED,
        ),
        Series::line(
            "",
            time,
            column(&outputs, move |o| -params.band_nm(o.reference_filtered_nm)),
            colors::RED,
        ),
    ];
    for k in 0..4 {
        torques.push(Series::line(
            VARIANT_NAMES[k],
            time,
            column(&outputs, move |o| o.variants_nm[k]),
            VARIANT_COLORS[k],
        ));
        deviations.push(Series::line(
            VARIANT_NAMES[k],
            time,
            column(&outputs, move |o| {
                o.variants_nm[k] - o.reference_filtered_nm
            }),
            VARIANT_COLORS[k],
        ));
    }
    torques.push(Series::line(
        "reference (filtered)",
        time,
        column(&outputs, |o| o.reference_filtered_nm),
        colors::BLACK,
    ));
    plot::figure(
        path,
        "time [s]",
        &[
            Panel {
                title: caption.to_string(),
                y_label: "torque [N·m]".to_string(),
                series: torques,
            },
            Panel {
                title: "Deviation from the reference".to_string(),
                y_label: "deviation [N·m]".to_string(),
                series: deviations,
            },
        ],
    )
}

fn signals_figure(
    path: &Path,
    time: &[f64],
    outputs: KeptView<'_>,
    log: &NominatedLog,
) -> Result<(), plot::PlotError> {
    let speeds = vec![
        Series::line(
            "engine speed",
            time,
            column(&outputs, |o| rad_s_to_rpm(o.engine_speed_rad_s)),
            colors::RED,
        ),
        Series::line(
            "turbine speed",
            time,
            column(&outputs, |o| rad_s_to_rpm(o.turbine_speed_rad_s)),
            colors::BLUE,
        ),
        Series::line(
            "gearbox output speed",
            time,
            column(&outputs, |o| rad_s_to_rpm(o.output_speed_rad_s)),
            colors::GREEN,
        ),
    ];
    let accelerations = vec![
        Series::line(
            "engine acceleration α_e",
            time,
            column(&outputs, |o| o.engine_acceleration_rad_s2),
            colors::BLUE,
        ),
        Series::line(
            "turbine acceleration α_t",
            time,
            column(&outputs, |o| o.turbine_acceleration_rad_s2),
            colors::CYAN,
        ),
    ];
    let oil = vec![Series::line(
        "oil temperature",
        time,
        log.get(Input::OilTemperature)
            .iter()
            .map(|&t| k_to_degc(t))
            .collect(),
        colors::BLACK,
    )];
    plot::figure(
        path,
        "time [s]",
        &[
            Panel {
                title: "Speeds (filtered)".to_string(),
                y_label: "speed [rpm]".to_string(),
                series: speeds,
            },
            Panel {
                title: "Accelerations of the filtered speeds".to_string(),
                y_label: "acceleration [rad/s²]".to_string(),
                series: accelerations,
            },
            Panel {
                title: "Transmission oil temperature".to_string(),
                y_label: "temperature [°C]".to_string(),
                series: oil,
            },
        ],
    )
}

fn residual_figure(path: &Path, tables: &Tables) -> Result<(), plot::PlotError> {
    let speeds_rpm: Vec<f64> = tables
        .residual
        .x()
        .iter()
        .map(|&w| rad_s_to_rpm(w))
        .collect();
    let values = tables.residual.y().to_vec();
    plot::figure(
        path,
        "engine speed [rpm]",
        &[Panel {
            title: "Residual (measurement uncertainty) loss Δ(ω_e) of the vehicle".to_string(),
            y_label: "Δ [N·m]".to_string(),
            series: vec![
                Series::line("residual table", &speeds_rpm, values.clone(), colors::BLUE),
                Series::line("table points", &speeds_rpm, values, colors::BLUE)
                    .with_style(Style::Points),
            ],
        }],
    )
}

#[allow(clippy::too_many_arguments)]
fn report_markdown(
    vehicle: &Vehicle,
    p: &crankcheck::params::ChainParameters,
    offsets: Option<(f64, f64)>,
    job: &Job,
    log: &NominatedLog,
    delay: &Result<crankcheck::signal::delay::DelayEstimate, String>,
    unaligned: &Comparison,
    aligned: &Comparison,
    figures: &[(String, String)],
    warnings: &[String],
    health: &LogHealth,
    flags: TableFlags<'_>,
) -> String {
    let failed = unaligned.plateaus.iter().filter(|r| !r.passed).count();
    let time = log.time_s();
    let mut md = String::new();
    let _ = writeln!(md, "# Crankshaft torque verification\n");
    match &health.not_evaluable {
        Some(reason) => {
            let _ = writeln!(md, "**NOT EVALUABLE**: {reason}.\n");
        }
        None => {
            let _ = writeln!(
                md,
                "**{}**: {} of {} evaluated plateaus outside {}.\n",
                verdict_word(unaligned.verdict),
                failed,
                unaligned.plateaus.len(),
                band_text(p)
            );
        }
    }
    let _ = writeln!(md, "| | |\n|:--|:--|");
    let _ = writeln!(md, "| log | `{}` |", job.log.display());
    let _ = writeln!(
        md,
        "| vehicle | {} (`{}`) |",
        vehicle.name,
        vehicle.path.display()
    );
    let _ = writeln!(
        md,
        "| samples | {} over {:.2} s, mean rate {:.2} Hz |",
        log.len(),
        time[time.len() - 1] - time[0],
        1.0 / log.mean_step_s()
    );
    if health.invalid_samples > 0 {
        let _ = writeln!(
            md,
            "| invalid inputs | {} samples not evaluated ({}) |",
            health.invalid_samples,
            health.invalid_counts()
        );
    }
    let _ = writeln!(
        md,
        "| filter | Butterworth order {}, cutoff {} Hz, zero-phase |",
        p.filter.order, p.filter.cutoff_hz
    );
    let _ = writeln!(md, "| band | {} |", band_text(p));
    let _ = writeln!(
        md,
        "| gate | gear {}, lock-up closed: {}, oil ≥ {:.1} °C, {} s after a shift |",
        p.gate.gear,
        p.gate.require_lockup_closed,
        k_to_degc(p.gate.min_oil_temperature_k),
        p.gate.settle_after_shift_s
    );
    let _ = writeln!(
        md,
        "| crankshaftTorque | engine inertia {}, residual loss {} |",
        if p.compensate_engine_inertia {
            "on"
        } else {
            "off"
        },
        if p.compensate_residual_loss {
            "on"
        } else {
            "off"
        }
    );
    if let Some((left, right)) = offsets {
        let _ = writeln!(
            md,
            "| wheel sensor offsets | {left:+.2} N·m left, {right:+.2} N·m right (auto-zero) |"
        );
    }
    match delay {
        Ok(d) => {
            let _ = writeln!(
                md,
                "| reference delay | {:.1} ms ({:.2} samples, correlation {:.4}){} |",
                1000.0 * d.delay_s,
                d.delay_samples,
                d.correlation,
                if d.at_lag_limit {
                    ", at the search limit"
                } else {
                    ""
                }
            );
        }
        Err(message) => {
            let _ = writeln!(md, "| reference delay | {message} |");
        }
    }
    let _ = writeln!(md, "\nPer-sample results: `processed.csv`.\n");
    let _ = writeln!(md, "## Plateaus (verdict: reference as received)\n");
    md.push_str(&plateau_table(&unaligned.plateaus, flags, true));
    let _ = writeln!(
        md,
        "\n## Plateaus, reference advanced by the estimated delay\n"
    );
    md.push_str(&plateau_table(&aligned.plateaus, flags, true));
    if let Some(o) = &unaligned.overall {
        let _ = writeln!(
            md,
            "\nOver all {} evaluated samples: mean deviation {:+.2} N·m, RMS {:.2} N·m, \
             max |deviation| {:.2} N·m, {:.1} % within the band.",
            o.samples,
            o.mean_deviation_nm,
            o.rms_deviation_nm,
            o.max_abs_deviation_nm,
            100.0 * o.share_within_tolerance
        );
    }
    if !figures.is_empty() {
        let _ = writeln!(md, "\n## Figures\n");
        for (file, caption) in figures {
            let _ = writeln!(md, "### {caption}\n\n![{caption}]({file})\n");
        }
    }
    if !warnings.is_empty() {
        let _ = writeln!(md, "\n## Warnings\n");
        for w in warnings {
            let _ = writeln!(md, "- {w}");
        }
    }
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longest_run_skips_invalid_and_non_finite() {
        let valid = [true, true, false, true, true, true, true];
        let a = [1.0, 1.0, 1.0, 1.0, f64::NAN, 1.0, 1.0];
        let b = [1.0; 7];
        // Runs: 0..2 (length 2), 3..4 (1), 5..7 (2): the first of the longest wins.
        assert_eq!(longest_run(&valid, &a, &b), Some(0..2));
        let valid = [false, true, true, true];
        assert_eq!(longest_run(&valid, &[1.0; 4], &[1.0; 4]), Some(1..4));
        assert_eq!(longest_run(&[false; 3], &[1.0; 3], &[1.0; 3]), None);
    }
}
