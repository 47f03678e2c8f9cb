//! `crankcheck spectrum`: the amplitude spectrum of one signal, to choose the filter cutoff
//! (the thesis's Fig. 12).
//!
//! The signal is a nominated chain input (`engineSpeed`, …: read from its column, converted to
//! SI) or any raw column of the log (kept as recorded). The time base is the nominated `time`
//! column when a vehicle is known, else a column named `time` in seconds. The spectrum is the
//! library's [`crankcheck::signal::spectrum::amplitude_spectrum`] with a Hann window; it is written
//! as `frequency_Hz,amplitude` and drawn up to 10 Hz with the configured cutoff marked.

use super::EXIT_PASS;
use super::health;
use super::log::{ColumnRequest, check_time, headers, mean_step, read_columns};
use super::plot::{self, Panel, Series, Style, colors};
use super::units::Unit;
use super::vehicle::{Input, Vehicle};
use anyhow::{Context, Result};
use crankcheck::signal::spectrum::{Window, amplitude_spectrum};
use std::path::PathBuf;

/// Highest frequency drawn \[Hz\].
pub const PLOT_MAX_HZ: f64 = 10.0;

/// A validated `spectrum` configuration.
#[derive(Debug, Clone)]
pub struct SpectrumConfig {
    pub log: PathBuf,
    pub signal: String,
    pub vehicle: Option<Vehicle>,
    pub out: PathBuf,
}

/// Refuses a signal with invalid samples ([`health::is_invalid`], the samples `verify` holds
/// and never evaluates), naming how many, the line of the first and any long dropout: a
/// spectrum needs every sample.
fn refuse_invalid(config: &SpectrumConfig, columns: &super::log::Columns) -> Result<()> {
    let values = &columns.values[1];
    let Some(first) = values.iter().position(|&v| health::is_invalid(v)) else {
        return Ok(());
    };
    let h = health::channel_health(&columns.values[0], values, true);
    let dropouts: Vec<String> = h
        .long_dropouts
        .iter()
        .map(|d| format!("{:.2} s from {:.2} s", d.duration_s, d.start_s))
        .collect();
    anyhow::bail!(
        "{}:{}: `{}` has {} invalid (not finite) samples of {}, the first on this line{}; \
         `verify` holds such samples and does not evaluate them, a spectrum needs every sample",
        config.log.display(),
        columns.first_data_line + first as u64,
        config.signal,
        h.invalid,
        values.len(),
        if dropouts.is_empty() {
            String::new()
        } else {
            format!(
                " (dropouts longer than {} s: {})",
                health::LONG_DROPOUT_S,
                dropouts.join(", ")
            )
        }
    )
}

/// Computes the amplitude spectrum of the chosen signal: reads the time base and the signal,
/// refuses invalid samples, writes the spectrum as a table and a figure and prints a summary.
pub fn run(config: &SpectrumConfig) -> Result<i32> {
    let (time_request, signal_request, unit_label) = column_requests(config)?;
    let columns = read_columns(&config.log, &[time_request, signal_request])?;
    for warning in check_time(&columns, 0)? {
        eprintln!("crankcheck: warning: {warning}");
    }
    refuse_invalid(config, &columns)?;
    let step = mean_step(&columns.values[0]);
    let spectrum = amplitude_spectrum(&columns.values[1], 1.0 / step, Window::Hann)
        .with_context(|| format!("{}: spectrum of `{}`", config.log.display(), config.signal))?;

    std::fs::create_dir_all(&config.out)
        .with_context(|| format!("{}: cannot create the folder", config.out.display()))?;
    let stem: String = config
        .signal
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let csv_path = config.out.join(format!("spectrum_{stem}.csv"));
    write_spectrum_csv(&csv_path, &spectrum)?;

    println!(
        "{}: `{}`, {} samples at {:.2} Hz, resolution {:.4} Hz; amplitude unit: {unit_label}",
        config.log.display(),
        config.signal,
        columns.values[1].len(),
        1.0 / step,
        spectrum.frequency_hz.get(1).copied().unwrap_or(0.0)
    );
    if let Some((f, a)) = spectrum.peak_above(0.1) {
        println!("largest component above 0.1 Hz: {a:.4} at {f:.3} Hz");
    }
    println!("table: {}", csv_path.display());
    let svg_path = config.out.join(format!("spectrum_{stem}.svg"));
    plot_spectrum(config, &svg_path, &spectrum, &unit_label);
    Ok(EXIT_PASS)
}

/// The columns to read — the time base, then the signal — and the signal's amplitude unit.
/// The time base is the nominated `time` column when a vehicle is known, else `time` in
/// seconds; the signal is a nominated input (converted to SI) or a raw column of the log
/// (kept as recorded), which must exist.
fn column_requests(config: &SpectrumConfig) -> Result<(ColumnRequest, ColumnRequest, String)> {
    let time_request = match &config.vehicle {
        Some(v) => {
            let n = v.signal(Input::Time);
            ColumnRequest {
                column: n.column.clone(),
                unit: Some(n.unit),
                flag: false,
                nominated_as: format!("time in {}", v.path.display()),
            }
        }
        None => ColumnRequest {
            column: "time".to_string(),
            unit: Some(Unit::Second),
            flag: false,
            nominated_as: "the time base (no vehicle.toml)".to_string(),
        },
    };
    let nominated = Input::from_name(&config.signal)
        .filter(|i| *i != Input::Time)
        .and_then(|input| config.vehicle.as_ref().map(|v| (input, v.signal(input))));
    let (signal_request, unit_label) = match nominated {
        Some((input, n)) => (
            ColumnRequest {
                column: n.column.clone(),
                unit: Some(n.unit),
                flag: input.is_flag(),
                nominated_as: format!("{} in {}", input.name(), n.column),
            },
            si_unit(n.unit).to_string(),
        ),
        None => {
            let columns = headers(&config.log)?;
            if !columns.contains(&config.signal) {
                anyhow::bail!(
                    "{}: `{}` is neither a nominated signal{} nor a column of the log{}",
                    config.log.display(),
                    config.signal,
                    if config.vehicle.is_some() {
                        ""
                    } else {
                        " (no vehicle.toml)"
                    },
                    super::log::close_matches_hint(&config.signal, &columns)
                );
            }
            (
                ColumnRequest {
                    column: config.signal.clone(),
                    unit: None,
                    flag: false,
                    nominated_as: "--signal".to_string(),
                },
                "as recorded".to_string(),
            )
        }
    };
    Ok((time_request, signal_request, unit_label))
}

/// Writes the spectrum as `frequency_Hz,amplitude` rows to `csv_path`.
fn write_spectrum_csv(
    csv_path: &std::path::Path,
    spectrum: &crankcheck::signal::spectrum::Spectrum,
) -> Result<()> {
    let mut writer = csv::Writer::from_path(csv_path)
        .with_context(|| format!("{}: cannot create", csv_path.display()))?;
    writer
        .write_record(["frequency_Hz", "amplitude"])
        .with_context(|| format!("{}: cannot write", csv_path.display()))?;
    for (f, a) in spectrum.frequency_hz.iter().zip(&spectrum.amplitude) {
        writer
            .write_record([f.to_string(), a.to_string()])
            .with_context(|| format!("{}: cannot write", csv_path.display()))?;
    }
    writer
        .flush()
        .with_context(|| format!("{}: cannot write", csv_path.display()))
}

/// Draws the spectrum up to [`PLOT_MAX_HZ`] with the vehicle's filter cutoff marked (when a
/// vehicle is known); a failure is a warning, not an error.
fn plot_spectrum(
    config: &SpectrumConfig,
    svg_path: &std::path::Path,
    spectrum: &crankcheck::signal::spectrum::Spectrum,
    unit_label: &str,
) {
    let keep: Vec<usize> = (0..spectrum.frequency_hz.len())
        .filter(|&k| spectrum.frequency_hz[k] <= PLOT_MAX_HZ)
        .collect();
    let freq: Vec<f64> = keep.iter().map(|&k| spectrum.frequency_hz[k]).collect();
    let amp: Vec<f64> = keep.iter().map(|&k| spectrum.amplitude[k]).collect();
    let mut series = vec![Series::line(
        &format!("amplitude of {}", config.signal),
        &freq,
        amp.clone(),
        colors::BLUE,
    )];
    let cutoff = config
        .vehicle
        .as_ref()
        .map(|v| v.parameters.filter.cutoff_hz);
    let cutoff_x;
    if let Some(fc) = cutoff {
        let top = amp.iter().copied().fold(0.0, f64::max);
        cutoff_x = [fc, fc];
        series.push(Series {
            name: format!("filter cutoff {fc} Hz"),
            x: &cutoff_x,
            y: vec![0.0, top],
            color: colors::RED,
            style: Style::Limit,
        });
    }
    match plot::figure(
        svg_path,
        "frequency [Hz]",
        &[Panel {
            title: format!("Amplitude spectrum of {} (Hann window)", config.signal),
            y_label: format!("amplitude [{unit_label}]"),
            series,
        }],
    ) {
        Ok(()) => println!("plot: {}", svg_path.display()),
        Err(error) => eprintln!("crankcheck: warning: {error}"),
    }
}

fn si_unit(unit: Unit) -> &'static str {
    match unit {
        Unit::Rpm | Unit::RadPerS => "rad/s",
        Unit::DegC | Unit::Kelvin => "K",
        Unit::NewtonMetre => "N·m",
        Unit::Second | Unit::Millisecond => "s",
        Unit::One => "1",
    }
}
