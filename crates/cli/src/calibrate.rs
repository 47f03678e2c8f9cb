//! `crankcheck calibrate`: the residual loss Δ(ω_e) from a coasting log (stage 9).
//!
//! The chain runs offline over the log; the coasting samples are those that pass the gate, whose
//! filtered reference torque is negative (fuel cut, the ECM's drag torque is trusted) and that
//! lie in a plateau of the reference (the comparison's rule: ±2 % for ≥ 1 s), so the torque
//! transitions into and out of fuel cut are left out.
//! For them `Δ_i = τ_ref,i − τ_conv,i − J_e·α_e,i` (`referenceTorqueFiltered − torque.converter`
//! minus the engine inertia term when `compensate_engine_inertia` is on: the thesis's fit "with
//! engine inertia influence", so that on the calibration run the full chain, residual and engine
//! inertia included, equals the reference; the ECM's torque excludes engine inertia) over the
//! filtered engine speed is fitted by the library's [`crankcheck::calibrate`]: a line and a two-segment
//! line with a break at the variable-valve-timing point (detected, or `--break-rpm`). The chosen
//! model is written as `speed_rpm,residual_Nm` in the chain's table format.

use super::EXIT_PASS;
use super::log::read_nominated;
use super::plot::{self, Panel, Series, Style, colors};
use super::units::rad_s_to_rpm;
use super::vehicle::Vehicle;
use anyhow::{Context, Result};
use crankcheck::calibrate::{
    BreakChoice, Continuity, ResidualFit, ResidualModel, fit_line, fit_piecewise,
};
use crankcheck::chain::{FilterMode, Tables, run_offline};
use crankcheck::compare::{PlateauSettings, find_plateaus};
use crankcheck::table::Curve;
use crankcheck::table::csv::write_residual;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The residual model written to the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Model {
    /// One straight line over the speed range.
    Line,
    /// Two lines with a step at the break (the VVT point).
    Piecewise,
}

/// Width of the ramp that represents the step of a piecewise fit in the table \[rpm\].
pub const JUMP_WIDTH_RPM: f64 = 10.0;

/// A validated `calibrate` configuration.
#[derive(Debug, Clone)]
pub struct CalibrateConfig {
    pub log: PathBuf,
    pub vehicle: Vehicle,
    pub tables: Tables,
    pub out: PathBuf,
    pub model: Model,
    /// `None`: detect the break.
    pub break_rpm: Option<f64>,
    pub plot: bool,
}

/// Calibrates the residual loss Δ from a coast-down log: runs the chain, collects the
/// coasting points, fits a line and a two-segment model, writes the chosen one as a table
/// (and, if asked, a figure of the fit) and prints a summary.
pub fn run(config: &CalibrateConfig) -> Result<i32> {
    let log = read_nominated(&config.log, &config.vehicle)?;
    let (params, offsets) = log.parameters(&config.vehicle)?;
    let params = &params;
    if let Some((left, right)) = offsets {
        println!("auto-zero: wheel sensor offsets {left:+.2} N·m (left), {right:+.2} N·m (right)");
    }
    for warning in &log.warnings {
        eprintln!("crankcheck: warning: {warning}");
    }
    super::verify::check_steps(&log, params)?;
    let samples = super::verify::raw_samples(&log)?;
    let outputs = run_offline(params, &config.tables, &samples, FilterMode::ZeroPhase)
        .with_context(|| format!("{}: the chain cannot run", config.log.display()))?;
    let points = coast_down(config, params, log.time_s(), &outputs)?;
    let line = fit_line(&points.speeds_rad_s, &points.residuals_nm)
        .with_context(|| format!("{}: line fit", config.log.display()))?;
    let break_choice = match config.break_rpm {
        Some(break_rpm) => BreakChoice::Fixed { break_rpm },
        None => BreakChoice::detect_default(),
    };
    let piecewise = fit_piecewise(
        &points.speeds_rad_s,
        &points.residuals_nm,
        break_choice,
        Continuity::Jump,
    );

    let mut text = fit_text(config, &points, &line, &piecewise)?;
    let chosen = match config.model {
        Model::Line => &line,
        Model::Piecewise => piecewise
            .as_ref()
            .map_err(|e| anyhow::anyhow!("{}: piecewise fit: {e}", config.log.display()))?,
    };
    write_table(config, chosen)?;
    writeln!(
        text,
        "wrote the {} model to {}",
        match config.model {
            Model::Line => "line",
            Model::Piecewise => "piecewise",
        },
        config.out.display()
    )?;
    print!("{text}");

    if config.plot {
        plot_fit(config, &points, &line, &piecewise);
    }
    Ok(EXIT_PASS)
}

/// The coast-down points the residual is fitted to, with the other variant for comparison.
struct CoastDown {
    speeds_rad_s: Vec<f64>,
    /// The fitted difference (with or without the engine inertia term, as the chain).
    residuals_nm: Vec<f64>,
    /// The difference the fit does not take, for comparison.
    other_nm: Vec<f64>,
    stretches: usize,
    fitted_label: &'static str,
    other_label: &'static str,
}

/// Collects the coasting samples: evaluated, finite, negative filtered reference, and inside
/// a plateau of the reference (±2 % for ≥ 1 s, the comparison's plateau rule), which leaves
/// out the torque transitions into and out of fuel cut. Beside the fitted difference it keeps
/// the thesis's Fig. 17 comparison: the difference with and without the engine inertia term;
/// the fit takes the one that matches the chain's `compensate_engine_inertia`.
fn coast_down(
    config: &CalibrateConfig,
    params: &crankcheck::params::ChainParameters,
    time: &[f64],
    outputs: &[crankcheck::chain::ChainOutputs],
) -> Result<CoastDown> {
    let reference: Vec<f64> = outputs.iter().map(|o| o.reference_filtered_nm).collect();
    let coasting: Vec<bool> = outputs
        .iter()
        .map(|o| {
            o.evaluation_valid
                && o.reference_filtered_nm < 0.0
                && o.stages.converter_nm.is_finite()
                && o.inputs.engine_speed_rad_s.is_finite()
        })
        .collect();
    let plateaus = find_plateaus(time, &reference, &coasting, &PlateauSettings::default())
        .with_context(|| format!("{}: plateau detection", config.log.display()))?;
    let mut speeds = Vec::new();
    let mut residuals = Vec::new();
    let with_inertia = params.compensate_engine_inertia;
    let mut other = Vec::new();
    for plateau in &plateaus {
        for o in &outputs[plateau.start_index..=plateau.end_index] {
            speeds.push(o.inputs.engine_speed_rad_s);
            let without_nm = o.reference_filtered_nm - o.stages.converter_nm;
            let with_nm =
                without_nm - params.inertia.engine_kgm2 * o.inputs.engine_acceleration_rad_s2;
            let (fitted, compared) = if with_inertia {
                (with_nm, without_nm)
            } else {
                (without_nm, with_nm)
            };
            residuals.push(fitted);
            other.push(compared);
        }
    }
    let (fitted_label, other_label) = if with_inertia {
        ("Δ = τ_ref − (τ_conv + J_e·α_e)", "τ_ref − τ_conv")
    } else {
        ("Δ = τ_ref − τ_conv", "τ_ref − (τ_conv + J_e·α_e)")
    };
    if speeds.is_empty() {
        anyhow::bail!(
            "{}: no coasting samples to fit (evaluated, reference torque < 0 and steady \
             within ±2 % for ≥ 1 s)",
            config.log.display()
        );
    }
    Ok(CoastDown {
        speeds_rad_s: speeds,
        residuals_nm: residuals,
        other_nm: other,
        stretches: plateaus.len(),
        fitted_label,
        other_label,
    })
}

/// The summary of the fits: the coasting points, the line, the other variant as a line for
/// comparison, and the piecewise fit (or why it was not fitted).
fn fit_text(
    config: &CalibrateConfig,
    points: &CoastDown,
    line: &ResidualFit,
    piecewise: &Result<ResidualFit, crankcheck::calibrate::CalibrationError>,
) -> Result<String> {
    let mut text = String::new();
    writeln!(
        text,
        "{}: {} coasting samples in {} stretches, from {:.0} to {:.0} rpm",
        config.log.display(),
        points.speeds_rad_s.len(),
        points.stretches,
        rad_s_to_rpm(line.speed_range_rad_s.0),
        rad_s_to_rpm(line.speed_range_rad_s.1)
    )?;
    writeln!(text, "line:      {}", describe(line))?;
    if let Ok(fit) = fit_line(&points.speeds_rad_s, &points.other_nm) {
        writeln!(
            text,
            "(fitted: {}; for comparison, {} as a line: {})",
            points.fitted_label,
            points.other_label,
            describe(&fit)
        )?;
    }
    match piecewise {
        Ok(fit) => writeln!(text, "piecewise: {}", describe(fit))?,
        Err(error) => writeln!(text, "piecewise: not fitted: {error}")?,
    }
    Ok(text)
}

/// Writes the chosen fit as the residual table (its step as a ramp of [`JUMP_WIDTH_RPM`]),
/// creating the output folder if needed.
fn write_table(config: &CalibrateConfig, chosen: &ResidualFit) -> Result<()> {
    let points = chosen.curve_points(JUMP_WIDTH_RPM);
    let curve = Curve::new(
        points
            .iter()
            .map(|p| p.0 * std::f64::consts::PI / 30.0)
            .collect(),
        points.iter().map(|p| p.1).collect(),
    )
    .with_context(|| {
        format!(
            "{}: the fitted curve is not a valid table",
            config.log.display()
        )
    })?;
    if let Some(dir) = config.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    std::fs::write(&config.out, write_residual(&curve))
        .with_context(|| format!("{}: cannot write", config.out.display()))
}

/// Draws the coasting points and the fits over engine speed next to the table (`.svg`); a
/// failure is a warning, not an error.
fn plot_fit(
    config: &CalibrateConfig,
    points: &CoastDown,
    line: &ResidualFit,
    piecewise: &Result<ResidualFit, crankcheck::calibrate::CalibrationError>,
) {
    let speeds = &points.speeds_rad_s;
    let path = config.out.with_extension("svg");
    let rpm: Vec<f64> = speeds.iter().map(|&w| rad_s_to_rpm(w)).collect();
    let mut order: Vec<usize> = (0..speeds.len()).collect();
    order.sort_by(|&a, &b| speeds[a].total_cmp(&speeds[b]));
    let sorted_rpm: Vec<f64> = order.iter().map(|&k| rpm[k]).collect();
    let mut series = vec![
        Series::line(
            points.fitted_label,
            &rpm,
            points.residuals_nm.clone(),
            colors::GREY,
        )
        .with_style(Style::Points),
        Series::line(
            &format!("{}, for comparison", points.other_label),
            &rpm,
            points.other_nm.clone(),
            colors::CYAN,
        )
        .with_style(Style::Points),
        Series::line(
            "line fit",
            &sorted_rpm,
            order.iter().map(|&k| line.model.at(speeds[k])).collect(),
            colors::BLUE,
        ),
    ];
    if let Ok(fit) = piecewise {
        series.push(Series::line(
            "two-segment fit",
            &sorted_rpm,
            order.iter().map(|&k| fit.model.at(speeds[k])).collect(),
            colors::RED,
        ));
    }
    let drawn = plot::figure(
        &path,
        "engine speed [rpm]",
        &[Panel {
            title: "Residual loss from the coast-down".to_string(),
            y_label: "Δ [N·m]".to_string(),
            series,
        }],
    );
    match drawn {
        Ok(()) => println!("plot: {}", path.display()),
        Err(error) => eprintln!("crankcheck: warning: {error}"),
    }
}

fn describe(fit: &ResidualFit) -> String {
    let per_1000 =
        |slope_nm_per_rad_s: f64| slope_nm_per_rad_s * 1000.0 * std::f64::consts::PI / 30.0;
    let at = |rpm: f64| fit.model.at(rpm * std::f64::consts::PI / 30.0);
    match fit.model {
        ResidualModel::Line(l) => format!(
            "Δ = {:+.3} N·m {:+.3} N·m per 1000 rpm; Δ(800 rpm) = {:+.2} N·m; RMS {:.3} N·m",
            l.intercept_nm,
            per_1000(l.slope_nm_per_rad_s),
            at(800.0),
            fit.rms_residual_nm
        ),
        ResidualModel::Piecewise {
            break_rad_s,
            below,
            above,
            ..
        } => {
            let b = rad_s_to_rpm(break_rad_s);
            format!(
                "break at {b:.0} rpm: below {:+.3} {:+.3}/1000 rpm, above {:+.3} {:+.3}/1000 rpm; \
                 Δ just below / above the break {:+.2} / {:+.2} N·m; RMS {:.3} N·m",
                below.intercept_nm,
                per_1000(below.slope_nm_per_rad_s),
                above.intercept_nm,
                per_1000(above.slope_nm_per_rad_s),
                below.at(break_rad_s),
                above.at(break_rad_s),
                fit.rms_residual_nm
            )
        }
    }
}
