//! Residual-loss calibration from a coasting log (stage 9).
//!
//! On a coast-down the ECM torque is trusted, so the residual ("measurement uncertainty") loss
//! is the difference `Δ_i = τ_ref,i − τ_conv,i` [N·m] at engine speed `ω_i` [rad/s]. It is fitted
//! by least squares (`nalgebra` SVD on a centred and scaled design matrix) as
//!
//! * a line `Δ(ω) = c₀ + c₁·ω` ([`fit_line`]), or
//! * two lines either side of a break speed `ω_b` ([`fit_piecewise`]): the thesis's Fig. 19
//!   shows a step at the variable-valve-timing point (≈ 3000 rpm), so by default
//!   ([`Continuity::Jump`]) the two segments are fitted independently (`ω < ω_b` and `ω ≥ ω_b`)
//!   and may jump at `ω_b`; [`Continuity::Continuous`] fits the hinge
//!   `Δ(ω) = c₀ + c₁·ω + c₂·max(0, ω − ω_b)` instead.
//!
//! The break is configured ([`BreakChoice::Fixed`]) or detected ([`BreakChoice::Detect`]):
//! every candidate on a grid from `min_rpm` to `max_rpm` in steps of `step_rpm` that leaves at
//! least `min_samples_per_side` samples on each side is fitted, and the candidate with the least
//! residual sum of squares wins (the lowest speed on ties).
//!
//! [`ResidualFit::curve_points`] samples the model as `(speed_rpm, residual_Nm)` for the
//! residual table (`speed_rpm,residual_Nm`): with a jump, the table holds the point at the break
//! on the lower line and a point `jump_width_rpm` above it on the upper line, so linear
//! interpolation reproduces both lines exactly outside that narrow ramp.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// rad/s per rpm.
pub const RAD_S_PER_RPM: f64 = std::f64::consts::PI / 30.0;

/// The smallest engine speed span a fitted line may rest on \[rpm\]: below it the slope is
/// not determined by the data (a coast-down spans thousands of rpm; a log at one speed
/// spans only its noise).
pub const MIN_SPAN_RPM: f64 = 200.0;

/// Why a residual loss could not be fitted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CalibrationError {
    /// Speeds and residuals differ in length.
    #[error("{speeds} engine speed samples but {residuals} residual samples")]
    LengthMismatch { speeds: usize, residuals: usize },
    /// A sample is NaN or infinite.
    #[error("{signal} sample {index} is not finite ({value})")]
    NonFinite {
        signal: &'static str,
        index: usize,
        value: f64,
    },
    /// Too few samples (or too few distinct speeds) for the model.
    #[error("{what}: needs at least {needed} samples with distinct speeds, got {got}")]
    TooFewSamples {
        what: String,
        needed: usize,
        got: usize,
    },
    /// A configuration value is out of range.
    #[error("{name} must be {expected}, got {value}")]
    InvalidParameter {
        name: &'static str,
        expected: &'static str,
        value: f64,
    },
    /// The samples of a line span too small a speed range to determine its slope.
    #[error(
        "{what}: the samples span {span_rpm:.1} rpm ({low_rpm:.0} to {high_rpm:.0} rpm); a line \
         needs at least {min_rpm:.0} rpm"
    )]
    SpanTooSmall {
        what: String,
        span_rpm: f64,
        low_rpm: f64,
        high_rpm: f64,
        min_rpm: f64,
    },
    /// A configured break leaves (almost) no samples on one side.
    #[error(
        "break at {break_rpm:.0} rpm: {below} samples below it and {above} at or above it (the \
         samples span {low_rpm:.0} to {high_rpm:.0} rpm); each side needs at least 2"
    )]
    BreakOutsideData {
        break_rpm: f64,
        below: usize,
        above: usize,
        low_rpm: f64,
        high_rpm: f64,
    },
    /// No candidate break leaves enough samples on both sides.
    #[error(
        "no break between {min_rpm} and {max_rpm} rpm leaves {min_samples_per_side} samples on \
         each side"
    )]
    NoBreakCandidate {
        min_rpm: f64,
        max_rpm: f64,
        min_samples_per_side: usize,
    },
}

/// A straight line `Δ(ω) = intercept + slope·ω`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// `c₀` [N·m] (the value at ω = 0).
    pub intercept_nm: f64,
    /// `c₁` [N·m per rad/s].
    pub slope_nm_per_rad_s: f64,
}

impl Line {
    /// The line at engine speed `speed_rad_s`.
    pub fn at(&self, speed_rad_s: f64) -> f64 {
        self.intercept_nm + self.slope_nm_per_rad_s * speed_rad_s
    }
}

/// Whether the two segments of a piecewise fit may jump at the break.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Continuity {
    /// Two independent lines (a step at the VVT point, as in the thesis).
    #[default]
    Jump,
    /// One continuous curve with a kink at the break.
    Continuous,
}

/// How the break speed is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BreakChoice {
    /// A configured break speed [rpm].
    Fixed { break_rpm: f64 },
    /// The least-squares best break on a grid.
    Detect {
        min_rpm: f64,
        max_rpm: f64,
        step_rpm: f64,
        min_samples_per_side: usize,
    },
}

impl BreakChoice {
    /// Detection between 1500 and 5000 rpm in 25 rpm steps, ≥ 10 samples per side.
    pub fn detect_default() -> Self {
        BreakChoice::Detect {
            min_rpm: 1500.0,
            max_rpm: 5000.0,
            step_rpm: 25.0,
            min_samples_per_side: 10,
        }
    }
}

/// The fitted residual-loss model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResidualModel {
    /// One line over the whole speed range.
    Line(Line),
    /// `below` for `ω < break`, `above` for `ω ≥ break`. With [`Continuity::Continuous`] both
    /// lines meet at the break.
    Piecewise {
        break_rad_s: f64,
        below: Line,
        above: Line,
        continuity: Continuity,
    },
}

impl ResidualModel {
    /// `Δ(ω)` [N·m] at engine speed `speed_rad_s`.
    pub fn at(&self, speed_rad_s: f64) -> f64 {
        match self {
            ResidualModel::Line(l) => l.at(speed_rad_s),
            ResidualModel::Piecewise {
                break_rad_s,
                below,
                above,
                ..
            } => {
                if speed_rad_s < *break_rad_s {
                    below.at(speed_rad_s)
                } else {
                    above.at(speed_rad_s)
                }
            }
        }
    }

    /// The break speed [rpm], if the model has one.
    pub fn break_rpm(&self) -> Option<f64> {
        match self {
            ResidualModel::Line(_) => None,
            ResidualModel::Piecewise { break_rad_s, .. } => Some(break_rad_s / RAD_S_PER_RPM),
        }
    }
}

/// A fit with its quality.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualFit {
    pub model: ResidualModel,
    /// `√(Σ (Δ_i − model(ω_i))² / n)` [N·m].
    pub rms_residual_nm: f64,
    /// Number of samples fitted.
    pub samples: usize,
    /// Lowest and highest engine speed in the data [rad/s].
    pub speed_range_rad_s: (f64, f64),
}

impl ResidualFit {
    /// The model sampled for a residual table, `(speed_rpm, residual_Nm)` with strictly
    /// increasing speeds over the data's speed range: the two ends, plus for a piecewise model
    /// the break on the lower line and, for a jump, `break + jump_width_rpm` on the upper line.
    pub fn curve_points(&self, jump_width_rpm: f64) -> Vec<(f64, f64)> {
        let (lo, hi) = self.speed_range_rad_s;
        let point = |w: f64| (w / RAD_S_PER_RPM, self.model.at(w));
        match self.model {
            ResidualModel::Line(_) => {
                if hi > lo {
                    vec![point(lo), point(hi)]
                } else {
                    vec![point(lo)]
                }
            }
            ResidualModel::Piecewise {
                break_rad_s,
                below,
                continuity,
                ..
            } => {
                let mut points = Vec::new();
                if lo < break_rad_s {
                    points.push(point(lo));
                }
                points.push((break_rad_s / RAD_S_PER_RPM, below.at(break_rad_s)));
                let after = match continuity {
                    Continuity::Jump => break_rad_s + jump_width_rpm.max(0.0) * RAD_S_PER_RPM,
                    Continuity::Continuous => break_rad_s,
                };
                if continuity == Continuity::Jump && after > break_rad_s {
                    points.push(point(after));
                }
                if hi > after {
                    points.push(point(hi));
                }
                points
            }
        }
    }
}

fn validate(speed_rad_s: &[f64], residual_nm: &[f64]) -> Result<(), CalibrationError> {
    if speed_rad_s.len() != residual_nm.len() {
        return Err(CalibrationError::LengthMismatch {
            speeds: speed_rad_s.len(),
            residuals: residual_nm.len(),
        });
    }
    for (signal, x) in [("engine speed", speed_rad_s), ("residual", residual_nm)] {
        if let Some(index) = x.iter().position(|v| !v.is_finite()) {
            return Err(CalibrationError::NonFinite {
                signal,
                index,
                value: x[index],
            });
        }
    }
    Ok(())
}

/// Least squares `min ‖A·c − y‖` with the columns of `A` given as functions of the speed,
/// solved by SVD after scaling each column to unit RMS. Returns the coefficients and the
/// residual sum of squares, or `None` when the problem is rank deficient.
fn least_squares(
    speeds: &[f64],
    values: &[f64],
    columns: &[&dyn Fn(f64) -> f64],
) -> Option<(Vec<f64>, f64)> {
    let n = speeds.len();
    let m = columns.len();
    if n < m {
        return None;
    }
    let mut a = DMatrix::from_fn(n, m, |i, j| columns[j](speeds[i]));
    let mut scales = vec![1.0; m];
    for (j, scale) in scales.iter_mut().enumerate() {
        let rms = (a.column(j).norm_squared() / n as f64).sqrt();
        if rms == 0.0 {
            return None;
        }
        *scale = rms;
        a.column_mut(j).scale_mut(1.0 / rms);
    }
    let y = DVector::from_column_slice(values);
    let svd = a.clone().svd(true, true);
    let max_sv = svd.singular_values.max();
    let min_sv = svd.singular_values.min();
    if max_sv.is_nan() || max_sv <= 0.0 || min_sv <= max_sv * 1e-10 {
        return None;
    }
    let c = svd.solve(&y, 0.0).ok()?;
    let rss = (&a * &c - &y).norm_squared();
    let coefficients = c.iter().zip(&scales).map(|(ci, s)| ci / s).collect();
    Some((coefficients, rss))
}

fn fit_line_raw(speeds: &[f64], values: &[f64]) -> Option<(Line, f64)> {
    // Centre the speed for conditioning: Δ = d₀ + c₁·(ω − ω̄).
    let mean = speeds.iter().sum::<f64>() / speeds.len().max(1) as f64;
    let one = |_: f64| 1.0;
    let centred = |w: f64| w - mean;
    let (c, rss) = least_squares(speeds, values, &[&one, &centred])?;
    Some((
        Line {
            intercept_nm: c[0] - c[1] * mean,
            slope_nm_per_rad_s: c[1],
        },
        rss,
    ))
}

fn range(speeds: &[f64]) -> (f64, f64) {
    speeds
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &w| {
            (lo.min(w), hi.max(w))
        })
}

/// Refuses speeds spanning less than [`MIN_SPAN_RPM`] (`what` names the fit).
fn check_span(what: &str, speeds: &[f64]) -> Result<(), CalibrationError> {
    let (lo, hi) = range(speeds);
    let span_rpm = (hi - lo) / RAD_S_PER_RPM;
    if speeds.is_empty() || span_rpm >= MIN_SPAN_RPM {
        return Ok(());
    }
    Err(CalibrationError::SpanTooSmall {
        what: what.to_string(),
        span_rpm,
        low_rpm: lo / RAD_S_PER_RPM,
        high_rpm: hi / RAD_S_PER_RPM,
        min_rpm: MIN_SPAN_RPM,
    })
}

/// Least-squares line through the coasting samples `(speed_rad_s[i], residual_nm[i])`;
/// refused when the speeds span less than [`MIN_SPAN_RPM`].
pub fn fit_line(speed_rad_s: &[f64], residual_nm: &[f64]) -> Result<ResidualFit, CalibrationError> {
    validate(speed_rad_s, residual_nm)?;
    if speed_rad_s.len() >= 2 {
        check_span("line fit", speed_rad_s)?;
    }
    let (line, rss) =
        fit_line_raw(speed_rad_s, residual_nm).ok_or_else(|| CalibrationError::TooFewSamples {
            what: "line fit".into(),
            needed: 2,
            got: speed_rad_s.len(),
        })?;
    Ok(ResidualFit {
        model: ResidualModel::Line(line),
        rms_residual_nm: (rss / speed_rad_s.len() as f64).sqrt(),
        samples: speed_rad_s.len(),
        speed_range_rad_s: range(speed_rad_s),
    })
}

/// The piecewise fit at one break, with its residual sum of squares.
fn fit_at_break(
    speeds: &[f64],
    values: &[f64],
    break_rad_s: f64,
    continuity: Continuity,
) -> Option<(ResidualModel, f64)> {
    match continuity {
        Continuity::Jump => {
            let (mut ws_lo, mut ys_lo, mut ws_hi, mut ys_hi) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for (&w, &y) in speeds.iter().zip(values) {
                if w < break_rad_s {
                    ws_lo.push(w);
                    ys_lo.push(y);
                } else {
                    ws_hi.push(w);
                    ys_hi.push(y);
                }
            }
            let (below, rss_lo) = fit_line_raw(&ws_lo, &ys_lo)?;
            let (above, rss_hi) = fit_line_raw(&ws_hi, &ys_hi)?;
            Some((
                ResidualModel::Piecewise {
                    break_rad_s,
                    below,
                    above,
                    continuity,
                },
                rss_lo + rss_hi,
            ))
        }
        Continuity::Continuous => {
            let one = |_: f64| 1.0;
            let centred = |w: f64| w - break_rad_s;
            let hinge = |w: f64| (w - break_rad_s).max(0.0);
            let (c, rss) = least_squares(speeds, values, &[&one, &centred, &hinge])?;
            // Δ = c₀ + c₁(ω − ω_b) + c₂·max(0, ω − ω_b)
            let below = Line {
                intercept_nm: c[0] - c[1] * break_rad_s,
                slope_nm_per_rad_s: c[1],
            };
            let above = Line {
                intercept_nm: c[0] - (c[1] + c[2]) * break_rad_s,
                slope_nm_per_rad_s: c[1] + c[2],
            };
            Some((
                ResidualModel::Piecewise {
                    break_rad_s,
                    below,
                    above,
                    continuity,
                },
                rss,
            ))
        }
    }
}

/// Two-segment fit of the coasting samples with the break configured or detected (see the
/// module documentation).
pub fn fit_piecewise(
    speed_rad_s: &[f64],
    residual_nm: &[f64],
    break_choice: BreakChoice,
    continuity: Continuity,
) -> Result<ResidualFit, CalibrationError> {
    validate(speed_rad_s, residual_nm)?;
    let n = speed_rad_s.len();
    let finish = |(model, rss): (ResidualModel, f64)| ResidualFit {
        model,
        rms_residual_nm: (rss / n as f64).sqrt(),
        samples: n,
        speed_range_rad_s: range(speed_rad_s),
    };
    match break_choice {
        BreakChoice::Fixed { break_rpm } => {
            if !(break_rpm.is_finite() && break_rpm > 0.0) {
                return Err(CalibrationError::InvalidParameter {
                    name: "break speed [rpm]",
                    expected: "a positive finite number",
                    value: break_rpm,
                });
            }
            let break_rad_s = break_rpm * RAD_S_PER_RPM;
            let (lower, upper): (Vec<f64>, Vec<f64>) =
                speed_rad_s.iter().partition(|&&w| w < break_rad_s);
            if lower.len() < 2 || upper.len() < 2 {
                let (lo, hi) = range(speed_rad_s);
                return Err(CalibrationError::BreakOutsideData {
                    break_rpm,
                    below: lower.len(),
                    above: upper.len(),
                    low_rpm: lo / RAD_S_PER_RPM,
                    high_rpm: hi / RAD_S_PER_RPM,
                });
            }
            if continuity == Continuity::Jump {
                check_span(
                    &format!("line below the break at {break_rpm:.0} rpm"),
                    &lower,
                )?;
                check_span(
                    &format!("line above the break at {break_rpm:.0} rpm"),
                    &upper,
                )?;
            } else {
                check_span("hinge fit", speed_rad_s)?;
            }
            fit_at_break(speed_rad_s, residual_nm, break_rad_s, continuity)
                .map(finish)
                .ok_or_else(|| CalibrationError::TooFewSamples {
                    what: format!("piecewise fit at {break_rpm} rpm (2 per side)"),
                    needed: 4,
                    got: n,
                })
        }
        BreakChoice::Detect {
            min_rpm,
            max_rpm,
            step_rpm,
            min_samples_per_side,
        } => {
            if !(step_rpm.is_finite() && step_rpm > 0.0) {
                return Err(CalibrationError::InvalidParameter {
                    name: "break search step [rpm]",
                    expected: "a positive finite number",
                    value: step_rpm,
                });
            }
            if !(min_rpm.is_finite() && max_rpm.is_finite() && min_rpm <= max_rpm) {
                return Err(CalibrationError::InvalidParameter {
                    name: "break search range maximum [rpm]",
                    expected: "finite and not below the minimum",
                    value: max_rpm,
                });
            }
            let per_side = min_samples_per_side.max(2);
            let candidates = ((max_rpm - min_rpm) / step_rpm).floor() as usize;
            let mut best: Option<(ResidualModel, f64)> = None;
            for i in 0..=candidates {
                let break_rad_s = (min_rpm + i as f64 * step_rpm) * RAD_S_PER_RPM;
                let below = speed_rad_s.iter().filter(|&&w| w < break_rad_s).count();
                if below < per_side || n - below < per_side {
                    continue;
                }
                // Each side's line must rest on a speed span that determines its slope.
                let side_span = |keep: &dyn Fn(f64) -> bool| {
                    let (lo, hi) = speed_rad_s
                        .iter()
                        .filter(|&&w| keep(w))
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &w| {
                            (lo.min(w), hi.max(w))
                        });
                    (hi - lo) / RAD_S_PER_RPM
                };
                if side_span(&|w| w < break_rad_s) < MIN_SPAN_RPM
                    || side_span(&|w| w >= break_rad_s) < MIN_SPAN_RPM
                {
                    continue;
                }
                if let Some(fit) = fit_at_break(speed_rad_s, residual_nm, break_rad_s, continuity)
                    && best.as_ref().is_none_or(|b| fit.1 < b.1)
                {
                    best = Some(fit);
                }
            }
            best.map(finish).ok_or(CalibrationError::NoBreakCandidate {
                min_rpm,
                max_rpm,
                min_samples_per_side: per_side,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic zero-mean disturbance in [−amplitude, amplitude] (a fixed sequence, so the
    /// fits are reproducible).
    fn wobble(i: usize, amplitude: f64) -> f64 {
        amplitude * ((i as f64 * 2.399_963).sin())
    }

    fn rpm(v: f64) -> f64 {
        v * RAD_S_PER_RPM
    }

    #[test]
    fn line_is_recovered_exactly_from_exact_data() {
        // Δ = −5 N·m + 0.01 N·m/(rad/s)·ω, sampled 80…580 rad/s.
        let w: Vec<f64> = (0..50).map(|i| 80.0 + 10.0 * i as f64).collect();
        let d: Vec<f64> = w.iter().map(|w| -5.0 + 0.01 * w).collect();
        let fit = fit_line(&w, &d).unwrap();
        let ResidualModel::Line(l) = fit.model else {
            panic!("line expected")
        };
        assert!((l.intercept_nm + 5.0).abs() < 1e-9);
        assert!((l.slope_nm_per_rad_s - 0.01).abs() < 1e-12);
        assert!(fit.rms_residual_nm < 1e-9);
        assert_eq!(fit.curve_points(1.0).len(), 2);
    }

    #[test]
    fn line_with_symmetric_disturbance_keeps_slope_and_reports_rms() {
        // Pairs of samples at the same speed with ±0.5 N·m: the least-squares line runs through
        // the pair means (the exact line), and the RMS residual is exactly 0.5 N·m.
        let mut w = Vec::new();
        let mut d = Vec::new();
        for i in 0..30 {
            let speed = 100.0 + 15.0 * i as f64;
            for s in [0.5, -0.5] {
                w.push(speed);
                d.push(2.0 - 0.004 * speed + s);
            }
        }
        let fit = fit_line(&w, &d).unwrap();
        let ResidualModel::Line(l) = fit.model else {
            panic!("line expected")
        };
        assert!((l.intercept_nm - 2.0).abs() < 1e-9);
        assert!((l.slope_nm_per_rad_s + 0.004).abs() < 1e-12);
        assert!((fit.rms_residual_nm - 0.5).abs() < 1e-9);
    }

    /// The thesis's shape (Fig. 19): −4 N·m at 800 rpm rising to +3 N·m at the VVT point
    /// 3000 rpm, then −2.5 N·m just above it rising to −2 N·m at 5500 rpm.
    fn thesis_like(speed_rpm: f64) -> f64 {
        if speed_rpm < 3000.0 {
            -4.0 + 7.0 * (speed_rpm - 800.0) / 2200.0
        } else {
            -2.5 + 0.5 * (speed_rpm - 3000.0) / 2500.0
        }
    }

    #[test]
    fn jump_at_known_break_is_detected_and_recovered() {
        // Coast-down 5500 → 800 rpm, one sample per 10 rpm, 0.2 N·m deterministic wobble.
        let speeds_rpm: Vec<f64> = (0..=470).map(|i| 5500.0 - 10.0 * i as f64 - 3.0).collect();
        let w: Vec<f64> = speeds_rpm.iter().map(|&s| rpm(s)).collect();
        let d: Vec<f64> = speeds_rpm
            .iter()
            .enumerate()
            .map(|(i, &s)| thesis_like(s) + wobble(i, 0.2))
            .collect();
        let fit = fit_piecewise(&w, &d, BreakChoice::detect_default(), Continuity::Jump).unwrap();
        let b = fit.model.break_rpm().unwrap();
        // Samples sit at …2997, 3007 rpm: any grid break in (2997, 3007] separates them alike;
        // the 25 rpm grid has exactly one there, 3000 rpm.
        assert!((b - 3000.0).abs() < 1e-9, "break {b}");
        for (s, expected) in [
            (800.0, -4.0),
            (2990.0, 2.968_181_818),
            (3000.0, -2.5),
            (5500.0, -2.0),
        ] {
            let got = fit.model.at(rpm(s));
            assert!((got - expected).abs() < 0.1, "{s} rpm: {got} vs {expected}");
        }
        assert!(fit.rms_residual_nm < 0.2 && fit.rms_residual_nm > 0.1);
        // The table reproduces the jump: lower line up to the break, upper line 1 rpm above.
        let pts = fit.curve_points(1.0);
        assert_eq!(pts.len(), 4);
        assert!((pts[1].0 - 3000.0).abs() < 1e-9 && (pts[2].0 - 3001.0).abs() < 1e-9);
        assert!(pts[1].1 > 2.8 && pts[2].1 < -2.3);
        assert!(pts.windows(2).all(|p| p[0].0 < p[1].0));
    }

    #[test]
    fn fixed_break_and_continuous_hinge() {
        // A continuous kink at 2500 rpm: Δ = 1 + 0.02·(ω − ω_b) below, slope −0.01 above.
        let wb = rpm(2500.0);
        let w: Vec<f64> = (0..100).map(|i| rpm(1000.0 + 40.0 * i as f64)).collect();
        let d: Vec<f64> = w
            .iter()
            .map(|&w| {
                1.0 + if w < wb {
                    0.02 * (w - wb)
                } else {
                    -0.01 * (w - wb)
                }
            })
            .collect();
        let fit = fit_piecewise(
            &w,
            &d,
            BreakChoice::Fixed { break_rpm: 2500.0 },
            Continuity::Continuous,
        )
        .unwrap();
        let ResidualModel::Piecewise { below, above, .. } = fit.model else {
            panic!("piecewise expected")
        };
        assert!((below.slope_nm_per_rad_s - 0.02).abs() < 1e-10);
        assert!((above.slope_nm_per_rad_s + 0.01).abs() < 1e-10);
        assert!((below.at(wb) - 1.0).abs() < 1e-9 && (above.at(wb) - 1.0).abs() < 1e-9);
        // Continuous: no extra point after the break.
        assert_eq!(fit.curve_points(1.0).len(), 3);
        // Detection on the hinge finds the kink among 2000…3000 rpm in 50 rpm steps.
        let fit = fit_piecewise(
            &w,
            &d,
            BreakChoice::Detect {
                min_rpm: 2000.0,
                max_rpm: 3000.0,
                step_rpm: 50.0,
                min_samples_per_side: 5,
            },
            Continuity::Continuous,
        )
        .unwrap();
        assert!((fit.model.break_rpm().unwrap() - 2500.0).abs() < 1e-9);
    }

    #[test]
    fn fits_on_too_small_a_speed_span_are_refused() {
        // One speed (2000 rpm) with rounding noise of 1e-12 rad/s: the slope is not determined.
        let w: Vec<f64> = (0..100)
            .map(|i| rpm(2000.0) + 1e-12 * (i % 3) as f64)
            .collect();
        let y: Vec<f64> = (0..100).map(|i| -5.0 + wobble(i, 0.5)).collect();
        let e = fit_line(&w, &y).unwrap_err();
        assert!(matches!(e, CalibrationError::SpanTooSmall { .. }), "{e}");
        assert!(
            e.to_string()
                .contains("line fit: the samples span 0.0 rpm (2000 to 2000 rpm)"),
            "{e}"
        );
        assert!(e.to_string().contains("at least 200 rpm"), "{e}");
        // 1000 … 1150 rpm: 150 rpm < 200 rpm.
        let w: Vec<f64> = (0..100).map(|i| rpm(1000.0 + 1.5 * i as f64)).collect();
        assert!(matches!(
            fit_line(&w, &y),
            Err(CalibrationError::SpanTooSmall { .. })
        ));
        // 1000 … 1297 rpm: fitted.
        let w: Vec<f64> = (0..100).map(|i| rpm(1000.0 + 3.0 * i as f64)).collect();
        assert!(fit_line(&w, &y).is_ok());
    }

    #[test]
    fn a_break_outside_the_data_names_the_empty_side() {
        // 1200 … 4500 rpm; a break at 900 rpm leaves nothing below it.
        let w: Vec<f64> = (0..300).map(|i| rpm(1200.0 + 11.0 * i as f64)).collect();
        let y = vec![-5.0; 300];
        let e = fit_piecewise(
            &w,
            &y,
            BreakChoice::Fixed { break_rpm: 900.0 },
            Continuity::Jump,
        )
        .unwrap_err();
        assert_eq!(
            e.to_string(),
            "break at 900 rpm: 0 samples below it and 300 at or above it (the samples span \
             1200 to 4489 rpm); each side needs at least 2"
        );
        // A break 50 rpm above the lowest speed: the lower line spans 44 rpm.
        let e = fit_piecewise(
            &w,
            &y,
            BreakChoice::Fixed { break_rpm: 1250.0 },
            Continuity::Jump,
        )
        .unwrap_err();
        assert!(
            e.to_string()
                .starts_with("line below the break at 1250 rpm: the samples span 44.0 rpm"),
            "{e}"
        );
    }

    #[test]
    fn bad_input_is_refused() {
        assert!(matches!(
            fit_line(&[1.0, 2.0], &[1.0]),
            Err(CalibrationError::LengthMismatch { .. })
        ));
        let e = fit_line(&[1.0, f64::NAN], &[1.0, 2.0]).unwrap_err();
        assert!(e.to_string().contains("engine speed sample 1"), "{e}");
        assert!(matches!(
            fit_line(&[100.0, 100.0, 100.0], &[1.0, 2.0, 3.0]),
            Err(CalibrationError::SpanTooSmall { .. })
        ));
        assert!(matches!(
            fit_line(&[100.0], &[1.0]),
            Err(CalibrationError::TooFewSamples { .. })
        ));
        let w = [100.0, 200.0, 300.0];
        assert!(matches!(
            fit_piecewise(
                &w,
                &[1.0; 3],
                BreakChoice::detect_default(),
                Continuity::Jump
            ),
            Err(CalibrationError::NoBreakCandidate { .. })
        ));
    }
}
