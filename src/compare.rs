//! Comparison, gating, plateau detection and per-plateau statistics (stage 11).
//!
//! Per sample: deviation `e = τ_crank − τ_ref` [N·m], relative deviation `e / |τ_ref|`, and
//! *within tolerance* when `|e| ≤ b(τ_ref)`, the **band** `b(τ) = max(tol·|τ|, b_min)`
//! ([`band_nm`]; tol = `tolerance`, default 0.05 = ±5 %; `b_min` = `toleranceAbsolute`,
//! default 5 N·m). Above `b_min/tol` (100 N·m by default) the band is the relative one; below
//! it the band stays at `b_min`, the order of the method's own uncertainty (residual loss,
//! spin losses), so a low-torque cruise is not judged more finely than it can be measured.
//!
//! **Gate** ([`is_evaluated`], [`gate_mask`]): a sample is evaluated when the engaged gear is the
//! evaluated gear, the lock-up clutch is closed, the oil is warm enough and the last gear change
//! lies at least `settle_after_shift_s` back. Over a log, the time since the last gear change is
//! measured from the time stamp of the first sample with the new gear; the start of the log
//! counts as a gear change (what happened before it is unknown).
//!
//! **Plateaus** ([`find_plateaus`]): stretches where the reference torque stays at one level.
//! Only *usable* samples take part (evaluated, with finite `τ_ref` and `τ_crank`). Scanning from
//! the first usable sample `i`, a window `[i, j]` grows one sample at a time while the next
//! sample is usable and, with it added, **every** sample of the window lies within `±w(m)` of
//! the window's mean `m`, `w(m) = max(level_tolerance·|m|, level_floor_nm)` (checked through
//! the window's minimum and maximum: `max − m ≤ w(m)` and `m − min ≤ w(m)`). When it cannot
//! grow further, the window is a plateau if `t_j − t_i ≥ min_duration_s` (default ±2 %, no
//! floor, 1 s; [`CompareSettings::for_parameters`] gives the level window the same floor as
//! the band, scaled by `level_tolerance/tolerance`); then the scan continues after
//! it, otherwise it restarts at `i + 1`. Plateaus therefore do not overlap, and a plateau's
//! *level* is its mean reference torque.
//!
//! **Per-plateau statistics** ([`DeviationStats`]): mean, RMS and maximum |deviation| in N·m and
//! relative, and the share of samples within tolerance. A plateau **passes** when its mean
//! deviation lies inside the band, `|ē| ≤ b(level)`, and at least `min_share_within` (default
//! 90 %) of its samples are within tolerance. The **verdict** is [`Verdict::Pass`] when there is
//! at least one plateau and all pass, [`Verdict::Fail`] when one fails, and
//! [`Verdict::NothingEvaluated`] when there is no plateau.
//!
//! Everything here is plain data; the command line turns it into tables and CSV.

use crate::params::{ChainParameters, Gate};
use thiserror::Error;

/// Why a comparison could not be made.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CompareError {
    /// A signal's length differs from the time vector's.
    #[error("{signal} has {actual} samples, the time vector {expected}")]
    LengthMismatch {
        signal: &'static str,
        expected: usize,
        actual: usize,
    },
    /// Time stamps must be finite and strictly increasing.
    #[error("time stamp {index} ({value} s) is not finite or not after the previous one")]
    BadTime { index: usize, value: f64 },
    /// A setting is out of range.
    #[error("{name} must be {expected}, got {value}")]
    InvalidSetting {
        name: &'static str,
        expected: &'static str,
        value: f64,
    },
}

/// Whether a sample is evaluated (the gate of stage 11): the engaged gear is `gate.gear`, the
/// lock-up clutch is closed (when `gate.require_lockup_closed`), the oil is at least
/// `gate.min_oil_temperature_k` warm, and the last gear change lies at least
/// `gate.settle_after_shift_s` back. A non-finite temperature or time fails the gate.
pub fn is_evaluated(
    gear: i32,
    lockup_closed: bool,
    oil_temperature_k: f64,
    time_since_gear_change_s: f64,
    gate: &Gate,
) -> bool {
    gear == gate.gear
        && (lockup_closed || !gate.require_lockup_closed)
        && oil_temperature_k >= gate.min_oil_temperature_k
        && time_since_gear_change_s >= gate.settle_after_shift_s
}

fn check_len(signal: &'static str, expected: usize, actual: usize) -> Result<(), CompareError> {
    if expected == actual {
        Ok(())
    } else {
        Err(CompareError::LengthMismatch {
            signal,
            expected,
            actual,
        })
    }
}

fn check_time(time_s: &[f64]) -> Result<(), CompareError> {
    for (index, &value) in time_s.iter().enumerate() {
        if !value.is_finite() || (index > 0 && value <= time_s[index - 1]) {
            return Err(CompareError::BadTime { index, value });
        }
    }
    Ok(())
}

/// The gate over whole signals (see the module documentation); one flag per sample.
pub fn gate_mask(
    time_s: &[f64],
    gear: &[i32],
    lockup_closed: &[bool],
    oil_temperature_k: &[f64],
    gate: &Gate,
) -> Result<Vec<bool>, CompareError> {
    let n = time_s.len();
    check_len("gear", n, gear.len())?;
    check_len("lock-up state", n, lockup_closed.len())?;
    check_len("oil temperature", n, oil_temperature_k.len())?;
    check_time(time_s)?;
    let mut last_change_s = time_s.first().copied().unwrap_or(0.0);
    Ok((0..n)
        .map(|i| {
            if i > 0 && gear[i] != gear[i - 1] {
                last_change_s = time_s[i];
            }
            is_evaluated(
                gear[i],
                lockup_closed[i],
                oil_temperature_k[i],
                time_s[i] - last_change_s,
                gate,
            )
        })
        .collect())
}

/// The half-width of the band at the reference `reference_nm` [N·m]:
/// `max(tolerance·|τ_ref|, floor_nm)` (see the module documentation). A non-finite
/// reference gives a non-finite band (no sample is within it).
pub fn band_nm(tolerance: f64, floor_nm: f64, reference_nm: f64) -> f64 {
    if reference_nm.is_finite() {
        (tolerance * reference_nm.abs()).max(floor_nm)
    } else {
        f64::NAN
    }
}

/// The comparison of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleComparison {
    /// `e = τ_crank − τ_ref` [N·m].
    pub deviation_nm: f64,
    /// `e / |τ_ref|` [1] (±∞ for a zero reference with a non-zero deviation, 0 for 0/0).
    pub relative_deviation: f64,
    /// `|e| ≤ max(tolerance·|τ_ref|, floor)` ([`band_nm`]).
    pub within_tolerance: bool,
}

/// Compares one sample of the processed crankshaft torque with the reference, against the
/// band `max(tolerance·|τ_ref|, floor_nm)`.
pub fn compare_sample(
    crank_nm: f64,
    reference_nm: f64,
    tolerance: f64,
    floor_nm: f64,
) -> SampleComparison {
    let deviation_nm = crank_nm - reference_nm;
    let relative_deviation = if deviation_nm == 0.0 {
        0.0
    } else {
        deviation_nm / reference_nm.abs()
    };
    SampleComparison {
        deviation_nm,
        relative_deviation,
        within_tolerance: deviation_nm.abs() <= band_nm(tolerance, floor_nm, reference_nm),
    }
}

/// Plateau detection settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateauSettings {
    /// Relative half-width of the level band (default 0.02 = ±2 %).
    pub level_tolerance: f64,
    /// Smallest half-width of the level band [N·m] (default 0: purely relative).
    pub level_floor_nm: f64,
    /// Shortest plateau, first to last sample [s] (default 1 s).
    pub min_duration_s: f64,
}

impl Default for PlateauSettings {
    fn default() -> Self {
        Self {
            level_tolerance: 0.02,
            level_floor_nm: 0.0,
            min_duration_s: 1.0,
        }
    }
}

/// A stretch of constant reference torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plateau {
    /// First sample.
    pub start_index: usize,
    /// Last sample (inclusive).
    pub end_index: usize,
    /// Time of the first sample [s].
    pub start_s: f64,
    /// Time of the last sample [s].
    pub end_s: f64,
    /// Mean reference torque [N·m].
    pub level_nm: f64,
}

impl Plateau {
    /// `end_s − start_s` [s].
    pub fn duration_s(&self) -> f64 {
        self.end_s - self.start_s
    }

    /// Number of samples.
    pub fn samples(&self) -> usize {
        self.end_index - self.start_index + 1
    }
}

fn within_level(min: f64, max: f64, mean: f64, settings: &PlateauSettings) -> bool {
    let band = band_nm(settings.level_tolerance, settings.level_floor_nm, mean);
    max - mean <= band && mean - min <= band
}

/// Plateaus of `reference_nm` among the samples flagged `usable` (see the module
/// documentation for the algorithm).
pub fn find_plateaus(
    time_s: &[f64],
    reference_nm: &[f64],
    usable: &[bool],
    settings: &PlateauSettings,
) -> Result<Vec<Plateau>, CompareError> {
    let n = time_s.len();
    check_len("reference torque", n, reference_nm.len())?;
    check_len("evaluation flags", n, usable.len())?;
    check_time(time_s)?;
    check_plateau_settings(settings)?;
    let ok = |k: usize| usable[k] && reference_nm[k].is_finite();
    let mut plateaus = Vec::new();
    let mut i = 0;
    while i < n {
        if !ok(i) {
            i += 1;
            continue;
        }
        let (mut sum, mut min, mut max) = (reference_nm[i], reference_nm[i], reference_nm[i]);
        let mut j = i;
        while j + 1 < n && ok(j + 1) {
            let x = reference_nm[j + 1];
            let (s, lo, hi) = (sum + x, min.min(x), max.max(x));
            let mean = s / (j + 2 - i) as f64;
            if !within_level(lo, hi, mean, settings) {
                break;
            }
            (sum, min, max) = (s, lo, hi);
            j += 1;
        }
        if time_s[j] - time_s[i] >= settings.min_duration_s {
            plateaus.push(Plateau {
                start_index: i,
                end_index: j,
                start_s: time_s[i],
                end_s: time_s[j],
                level_nm: sum / (j + 1 - i) as f64,
            });
            i = j + 1;
        } else {
            i += 1;
        }
    }
    Ok(plateaus)
}

fn check_plateau_settings(settings: &PlateauSettings) -> Result<(), CompareError> {
    if !(settings.level_tolerance.is_finite() && settings.level_tolerance >= 0.0) {
        return Err(CompareError::InvalidSetting {
            name: "plateau level tolerance",
            expected: "a finite number ≥ 0",
            value: settings.level_tolerance,
        });
    }
    if !(settings.level_floor_nm.is_finite() && settings.level_floor_nm >= 0.0) {
        return Err(CompareError::InvalidSetting {
            name: "plateau level floor [N·m]",
            expected: "a finite number ≥ 0",
            value: settings.level_floor_nm,
        });
    }
    if !(settings.min_duration_s.is_finite() && settings.min_duration_s > 0.0) {
        return Err(CompareError::InvalidSetting {
            name: "minimum plateau duration [s]",
            expected: "a positive finite number",
            value: settings.min_duration_s,
        });
    }
    Ok(())
}

/// Deviation statistics over a set of samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviationStats {
    /// Number of samples.
    pub samples: usize,
    /// Mean deviation `ē` [N·m].
    pub mean_deviation_nm: f64,
    /// RMS deviation [N·m].
    pub rms_deviation_nm: f64,
    /// Maximum |deviation| [N·m].
    pub max_abs_deviation_nm: f64,
    /// Mean relative deviation [1] (over the samples with a finite relative deviation).
    pub mean_relative_deviation: f64,
    /// RMS relative deviation [1] (same samples).
    pub rms_relative_deviation: f64,
    /// Maximum |relative deviation| [1] (same samples).
    pub max_abs_relative_deviation: f64,
    /// Share of samples within tolerance, 0…1.
    pub share_within_tolerance: f64,
}

impl DeviationStats {
    /// Statistics of the given sample comparisons; `None` for no samples.
    pub fn of<'a>(samples: impl IntoIterator<Item = &'a SampleComparison>) -> Option<Self> {
        let (mut n, mut sum, mut sq, mut max) = (0usize, 0.0, 0.0, 0.0_f64);
        let (mut nr, mut rsum, mut rsq, mut rmax) = (0usize, 0.0, 0.0, 0.0_f64);
        let mut within = 0usize;
        for s in samples {
            n += 1;
            sum += s.deviation_nm;
            sq += s.deviation_nm * s.deviation_nm;
            max = max.max(s.deviation_nm.abs());
            if s.relative_deviation.is_finite() {
                nr += 1;
                rsum += s.relative_deviation;
                rsq += s.relative_deviation * s.relative_deviation;
                rmax = rmax.max(s.relative_deviation.abs());
            }
            within += usize::from(s.within_tolerance);
        }
        if n == 0 {
            return None;
        }
        let nf = n as f64;
        let (rmean, rrms) = if nr > 0 {
            (rsum / nr as f64, (rsq / nr as f64).sqrt())
        } else {
            (f64::NAN, f64::NAN)
        };
        Some(Self {
            samples: n,
            mean_deviation_nm: sum / nf,
            rms_deviation_nm: (sq / nf).sqrt(),
            max_abs_deviation_nm: max,
            mean_relative_deviation: rmean,
            rms_relative_deviation: rrms,
            max_abs_relative_deviation: if nr > 0 { rmax } else { f64::NAN },
            share_within_tolerance: within as f64 / nf,
        })
    }
}

/// One plateau with its statistics and result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateauReport {
    pub plateau: Plateau,
    /// Over the plateau's samples not excluded from the verdict.
    pub stats: DeviationStats,
    /// The plateau's samples excluded from its statistics and verdict (see
    /// [`compare_excluding`]).
    pub excluded_samples: usize,
    /// `|ē| ≤ max(tolerance·|level|, floor)` and share within tolerance ≥ `min_share_within`.
    pub passed: bool,
}

/// The overall result of a comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// At least one plateau, and every plateau passed.
    Pass,
    /// At least one plateau failed.
    Fail,
    /// No plateau was found among the evaluated samples.
    NothingEvaluated,
}

/// Settings of a comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompareSettings {
    /// Relative band (default 0.05 = ±5 %; `tolerance` of the chain parameters).
    pub tolerance: f64,
    /// Smallest half-width of the band [N·m] (default 5; `toleranceAbsolute`).
    pub tolerance_absolute_nm: f64,
    /// Plateau detection.
    pub plateau: PlateauSettings,
    /// Share of a plateau's samples that must be within tolerance for it to pass (default 0.9).
    pub min_share_within: f64,
}

impl Default for CompareSettings {
    fn default() -> Self {
        Self {
            tolerance: 0.05,
            tolerance_absolute_nm: 5.0,
            plateau: PlateauSettings::default(),
            min_share_within: 0.9,
        }
    }
}

impl CompareSettings {
    /// The settings of a chain parameter set: its `tolerance` and `toleranceAbsolute`, and a
    /// plateau level window that keeps the band's shape: relative ±`level_tolerance`, with
    /// the band's floor scaled by `level_tolerance/tolerance` (2 N·m for ±2 % against ±5 %
    /// and 5 N·m), so the level window stays the same fraction of the band at every torque.
    pub fn for_parameters(params: &ChainParameters) -> Self {
        let default = Self::default();
        let level_floor_nm = if params.tolerance > 0.0 {
            params.tolerance_absolute_nm * default.plateau.level_tolerance / params.tolerance
        } else {
            0.0
        };
        Self {
            tolerance: params.tolerance,
            tolerance_absolute_nm: params.tolerance_absolute_nm,
            plateau: PlateauSettings {
                level_floor_nm,
                ..default.plateau
            },
            ..default
        }
    }

    /// The band's half-width at `reference_nm` ([`band_nm`]).
    pub fn band_nm(&self, reference_nm: f64) -> f64 {
        band_nm(self.tolerance, self.tolerance_absolute_nm, reference_nm)
    }
}

/// The comparison of a whole log.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Per sample (all samples, evaluated or not).
    pub samples: Vec<SampleComparison>,
    /// Per sample: evaluated (gate passed) and both torques finite.
    pub usable: Vec<bool>,
    /// Statistics over all usable samples (`None` when there are none).
    pub overall: Option<DeviationStats>,
    /// The plateaus in time order (those with at least one sample not excluded).
    pub plateaus: Vec<PlateauReport>,
    /// Plateaus whose every sample was excluded (not judged).
    pub excluded_plateaus: usize,
    pub verdict: Verdict,
}

/// Compares `crank_nm` with `reference_nm` at `time_s`; `evaluated` is the gate (e.g. from
/// [`gate_mask`]).
pub fn compare(
    time_s: &[f64],
    crank_nm: &[f64],
    reference_nm: &[f64],
    evaluated: &[bool],
    settings: &CompareSettings,
) -> Result<Comparison, CompareError> {
    compare_excluding(time_s, crank_nm, reference_nm, evaluated, &[], settings)
}

/// [`compare`] with the samples flagged in `excluded` (empty: none) left out of every
/// statistic and verdict, though they take part in finding the plateaus (so a plateau is
/// not split by them, and each plateau counts its excluded samples): e.g. samples whose
/// table lookups were clamped, where the chain's result is an extrapolation.
pub fn compare_excluding(
    time_s: &[f64],
    crank_nm: &[f64],
    reference_nm: &[f64],
    evaluated: &[bool],
    excluded: &[bool],
    settings: &CompareSettings,
) -> Result<Comparison, CompareError> {
    let n = time_s.len();
    check_len("crankshaft torque", n, crank_nm.len())?;
    check_len("reference torque", n, reference_nm.len())?;
    check_len("evaluation flags", n, evaluated.len())?;
    if !excluded.is_empty() {
        check_len("exclusion flags", n, excluded.len())?;
    }
    let is_excluded = |k: usize| excluded.get(k).copied().unwrap_or(false);
    if !(settings.tolerance.is_finite() && settings.tolerance >= 0.0) {
        return Err(CompareError::InvalidSetting {
            name: "tolerance",
            expected: "a finite number ≥ 0",
            value: settings.tolerance,
        });
    }
    if !(settings.tolerance_absolute_nm.is_finite() && settings.tolerance_absolute_nm >= 0.0) {
        return Err(CompareError::InvalidSetting {
            name: "toleranceAbsolute [N·m]",
            expected: "a finite number ≥ 0",
            value: settings.tolerance_absolute_nm,
        });
    }
    if !(0.0..=1.0).contains(&settings.min_share_within) {
        return Err(CompareError::InvalidSetting {
            name: "minimum share within tolerance",
            expected: "between 0 and 1",
            value: settings.min_share_within,
        });
    }
    let samples: Vec<SampleComparison> = crank_nm
        .iter()
        .zip(reference_nm)
        .map(|(&c, &r)| compare_sample(c, r, settings.tolerance, settings.tolerance_absolute_nm))
        .collect();
    let usable: Vec<bool> = (0..n)
        .map(|i| evaluated[i] && crank_nm[i].is_finite() && reference_nm[i].is_finite())
        .collect();
    let overall = DeviationStats::of(
        (0..n)
            .filter(|&k| usable[k] && !is_excluded(k))
            .map(|k| &samples[k]),
    );
    let found = find_plateaus(time_s, reference_nm, &usable, &settings.plateau)?;
    let total = found.len();
    let plateaus: Vec<PlateauReport> = found
        .into_iter()
        .filter_map(|plateau| {
            let range = plateau.start_index..=plateau.end_index;
            let excluded_samples = range.clone().filter(|&k| is_excluded(k)).count();
            let stats =
                DeviationStats::of(range.filter(|&k| !is_excluded(k)).map(|k| &samples[k]))?;
            let passed = stats.mean_deviation_nm.abs() <= settings.band_nm(plateau.level_nm)
                && stats.share_within_tolerance >= settings.min_share_within;
            Some(PlateauReport {
                plateau,
                stats,
                excluded_samples,
                passed,
            })
        })
        .collect();
    let excluded_plateaus = total - plateaus.len();
    let verdict = if plateaus.is_empty() {
        Verdict::NothingEvaluated
    } else if plateaus.iter().all(|p| p.passed) {
        Verdict::Pass
    } else {
        Verdict::Fail
    };
    Ok(Comparison {
        samples,
        usable,
        overall,
        plateaus,
        excluded_plateaus,
        verdict,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(n: usize) -> Vec<f64> {
        (0..n).map(|i| i as f64 * 0.01).collect()
    }

    #[test]
    fn sample_comparison_hand_values() {
        // 262 vs 250: e = 12, 12/250 = 0.048, inside ±5 % (12.5 N·m).
        let s = compare_sample(262.0, 250.0, 0.05, 0.0);
        assert_eq!(s.deviation_nm, 12.0);
        assert!((s.relative_deviation - 0.048).abs() < 1e-15);
        assert!(s.within_tolerance);
        // Coasting: −30 vs −25: e = −5, −5/25 = −0.2, outside (1.25 N·m, no floor).
        let s = compare_sample(-30.0, -25.0, 0.05, 0.0);
        assert_eq!(s.deviation_nm, -5.0);
        assert!((s.relative_deviation + 0.2).abs() < 1e-15);
        assert!(!s.within_tolerance);
        assert!(
            compare_sample(1.0, 0.0, 0.05, 0.0)
                .relative_deviation
                .is_infinite()
        );
        assert_eq!(compare_sample(0.0, 0.0, 0.05, 0.0).relative_deviation, 0.0);
    }

    #[test]
    fn band_has_a_floor_at_low_torque() {
        // ±5 %, at least 5 N·m: 20 N·m → 5 N·m (1 N·m relative), 100 N·m → 5, 300 N·m → 15.
        assert_eq!(band_nm(0.05, 5.0, 20.0), 5.0);
        assert_eq!(band_nm(0.05, 5.0, -30.0), 5.0);
        assert_eq!(band_nm(0.05, 5.0, 100.0), 5.0);
        assert_eq!(band_nm(0.05, 5.0, 300.0), 15.0);
        assert!(band_nm(0.05, 5.0, f64::NAN).is_nan());
        // +3 N·m at a 20 N·m cruise: +15 %, outside ±5 % alone, inside the 5 N·m floor.
        assert!(!compare_sample(23.0, 20.0, 0.05, 0.0).within_tolerance);
        assert!(compare_sample(23.0, 20.0, 0.05, 5.0).within_tolerance);
        assert!(compare_sample(25.0, 20.0, 0.05, 5.0).within_tolerance);
        assert!(!compare_sample(25.1, 20.0, 0.05, 5.0).within_tolerance);
        // Above 100 N·m the relative band rules: 16 N·m at 300 N·m is outside 15 N·m.
        assert!(!compare_sample(316.0, 300.0, 0.05, 5.0).within_tolerance);
        assert!(!compare_sample(f64::NAN, 20.0, 0.05, 5.0).within_tolerance);
    }

    #[test]
    fn low_torque_plateau_judged_against_the_floor() {
        // 100 Hz, 2 s at a 20 N·m reference, processed torque 3 N·m below it (−15 %).
        let t = times(200);
        let r = vec![20.0; 200];
        let crank = vec![17.0; 200];
        let relative_only = CompareSettings {
            tolerance_absolute_nm: 0.0,
            ..CompareSettings::default()
        };
        let c = compare(&t, &crank, &r, &[true; 200], &relative_only).unwrap();
        assert_eq!(c.verdict, Verdict::Fail);
        let c = compare(&t, &crank, &r, &[true; 200], &CompareSettings::default()).unwrap();
        assert_eq!(c.verdict, Verdict::Pass);
        assert_eq!(c.plateaus[0].stats.share_within_tolerance, 1.0);
        // 6 N·m below: outside the 5 N·m floor.
        let crank = vec![14.0; 200];
        let c = compare(&t, &crank, &r, &[true; 200], &CompareSettings::default()).unwrap();
        assert_eq!(c.verdict, Verdict::Fail);
        let bad = CompareSettings {
            tolerance_absolute_nm: -1.0,
            ..CompareSettings::default()
        };
        assert!(compare(&t, &crank, &r, &[true; 200], &bad).is_err());
    }

    #[test]
    fn settings_for_parameters_scale_the_level_floor() {
        let p = ChainParameters::default();
        let s = CompareSettings::for_parameters(&p);
        assert_eq!((s.tolerance, s.tolerance_absolute_nm), (0.05, 5.0));
        // 5 N·m · 0.02 / 0.05 = 2 N·m.
        assert!((s.plateau.level_floor_nm - 2.0).abs() < 1e-12);
        // A reference wandering ±1.5 N·m about 10 N·m (±15 %) for 2 s is one plateau with
        // the 2 N·m floor, none with the purely relative ±2 % window.
        let t = times(200);
        let r: Vec<f64> = (0..200)
            .map(|i| 10.0 + if i % 2 == 0 { 1.5 } else { -1.5 })
            .collect();
        let with_floor = find_plateaus(&t, &r, &[true; 200], &s.plateau).unwrap();
        assert_eq!(with_floor.len(), 1);
        assert_eq!(
            (with_floor[0].start_index, with_floor[0].end_index),
            (0, 199)
        );
        let relative = find_plateaus(&t, &r, &[true; 200], &PlateauSettings::default()).unwrap();
        assert!(relative.is_empty());
    }

    #[test]
    fn gate_waits_half_a_second_after_each_gear_change() {
        let gate = Gate::default();
        // 100 Hz, 2nd gear for 1 s, then 3rd gear; warm oil, lock-up closed.
        let t = times(300);
        let gear: Vec<i32> = (0..300).map(|i| if i < 100 { 2 } else { 3 }).collect();
        let lockup = vec![true; 300];
        let mut oil = vec![350.0; 300];
        oil[250] = 340.0; // cold sample: 66.85 °C < 70 °C
        let mask = gate_mask(&t, &gear, &lockup, &oil, &gate).unwrap();
        // The change is at t = 1.00 s; evaluated from t = 1.50 s (sample 150) on.
        assert!(mask[..150].iter().all(|m| !m));
        assert!(mask[150] && mask[249] && !mask[250] && mask[251]);
        let mut unlocked = lockup.clone();
        unlocked[200] = false;
        assert!(!gate_mask(&t, &gear, &unlocked, &oil, &gate).unwrap()[200]);
        assert!(is_evaluated(3, true, 343.15, 0.5, &gate));
        assert!(!is_evaluated(3, true, f64::NAN, 0.5, &gate));
        assert!(!is_evaluated(3, true, 343.15, 0.49, &gate));
    }

    #[test]
    fn gate_refuses_bad_time_and_lengths() {
        let gate = Gate::default();
        let e = gate_mask(&[0.0, 0.01, 0.01], &[3; 3], &[true; 3], &[350.0; 3], &gate);
        assert_eq!(
            e,
            Err(CompareError::BadTime {
                index: 2,
                value: 0.01
            })
        );
        let e = gate_mask(&[0.0, 0.01], &[3; 3], &[true; 2], &[350.0; 2], &gate).unwrap_err();
        assert!(e.to_string().contains("gear has 3 samples"), "{e}");
    }

    /// A hand-made reference at 100 Hz (sample i at t = i/100 s):
    /// * i 0…99: 100 + 10·sin(2π·2 Hz·t) N·m — never within ±2 % for 1 s;
    /// * i 100…299: 250 ± 2 N·m alternating (252 on even i) — a 1.99 s plateau at 250 N·m;
    /// * i 300…369: 300 N·m — only 0.69 s, not a plateau;
    /// * i 370…549: 347 → 353 N·m linear drift — within ±2 % of its mean: a 1.79 s plateau;
    /// * i 550…649: 40 N·m — 0.99 s, not a plateau.
    fn reference() -> Vec<f64> {
        (0..650)
            .map(|i| {
                let t = i as f64 * 0.01;
                match i {
                    0..100 => 100.0 + 10.0 * (2.0 * std::f64::consts::PI * 2.0 * t).sin(),
                    100..300 => 250.0 + if i % 2 == 0 { 2.0 } else { -2.0 },
                    300..370 => 300.0,
                    370..550 => 347.0 + 6.0 * (i - 370) as f64 / 179.0,
                    _ => 40.0,
                }
            })
            .collect()
    }

    #[test]
    fn plateaus_of_a_hand_made_reference() {
        let t = times(650);
        let r = reference();
        let p = find_plateaus(&t, &r, &[true; 650], &PlateauSettings::default()).unwrap();
        assert_eq!(p.len(), 2, "{p:?}");
        // 250 N·m: 100 × 252 + 100 × 248 over 200 samples = 250 exactly. Adding the first
        // 300 N·m sample gives a mean of 50300/201 = 250.25 and 300 − 250.25 > 2 % of it.
        assert_eq!((p[0].start_index, p[0].end_index), (100, 299));
        assert!((p[0].level_nm - 250.0).abs() < 1e-9);
        assert!((p[0].start_s - 1.0).abs() < 1e-12 && (p[0].end_s - 2.99).abs() < 1e-12);
        assert!((p[0].duration_s() - 1.99).abs() < 1e-9);
        assert_eq!(p[0].samples(), 200);
        // The drift is symmetric about 350 N·m: level 350, half range 3 N·m < 2 % of 347.
        assert_eq!((p[1].start_index, p[1].end_index), (370, 549));
        assert!((p[1].level_nm - 350.0).abs() < 1e-9);
    }

    #[test]
    fn gated_samples_split_plateaus() {
        let t = times(650);
        let r = reference();
        let mut usable = vec![true; 650];
        // Gate out 4.50–4.70 s: the 350 N·m stretch splits into 3.70–4.49 s and 4.71–5.49 s,
        // both shorter than 1 s.
        for u in &mut usable[450..471] {
            *u = false;
        }
        let p = find_plateaus(&t, &r, &usable, &PlateauSettings::default()).unwrap();
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].start_index, p[0].end_index), (100, 299));
        let short = PlateauSettings {
            min_duration_s: 0.5,
            ..PlateauSettings::default()
        };
        // With 0.5 s minimum: 250, 300 (0.69 s), the two halves of the 350 N·m stretch
        // (0.79 s, 0.78 s) and 40 N·m (0.99 s).
        let p = find_plateaus(&t, &r, &usable, &short).unwrap();
        let starts: Vec<usize> = p.iter().map(|p| p.start_index).collect();
        assert_eq!(starts, vec![100, 300, 370, 471, 550]);
        assert!(
            find_plateaus(
                &t,
                &r,
                &usable,
                &PlateauSettings {
                    min_duration_s: 0.0,
                    ..short
                }
            )
            .is_err()
        );
    }

    #[test]
    fn per_plateau_statistics_and_verdict() {
        let t = times(650);
        let r = reference();
        // Processed torque: +10 N·m everywhere (4 % of 250, 2.9 % of 350): both pass.
        let crank: Vec<f64> = r.iter().map(|v| v + 10.0).collect();
        let settings = CompareSettings::default();
        let c = compare(&t, &crank, &r, &[true; 650], &settings).unwrap();
        assert_eq!(c.plateaus.len(), 2);
        assert_eq!(c.verdict, Verdict::Pass);
        let s = c.plateaus[1].stats;
        assert_eq!(s.samples, 180);
        assert!((s.mean_deviation_nm - 10.0).abs() < 1e-9);
        assert!((s.rms_deviation_nm - 10.0).abs() < 1e-9);
        assert!((s.max_abs_deviation_nm - 10.0).abs() < 1e-9);
        assert_eq!(s.share_within_tolerance, 1.0);
        // Largest relative deviation at the lowest reference, 347 N·m.
        assert!((s.max_abs_relative_deviation - 10.0 / 347.0).abs() < 1e-12);
        // On the 250 plateau: 10/248 at the low samples, 10/252 at the high ones.
        let s = c.plateaus[0].stats;
        let mean_rel = 0.5 * (10.0 / 248.0 + 10.0 / 252.0);
        assert!((s.mean_relative_deviation - mean_rel).abs() < 1e-12);

        // −15 N·m on the 250 N·m plateau only: 6 % > 5 %: that plateau fails.
        let crank: Vec<f64> = r
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if (100..300).contains(&i) {
                    v - 15.0
                } else {
                    *v
                }
            })
            .collect();
        let c = compare(&t, &crank, &r, &[true; 650], &settings).unwrap();
        assert_eq!(c.verdict, Verdict::Fail);
        assert!(!c.plateaus[0].passed && c.plateaus[1].passed);
        // 15 N·m > 0.05·252 = 12.6 N·m: no sample of that plateau is within tolerance.
        assert_eq!(c.plateaus[0].stats.share_within_tolerance, 0.0);
        // Overall: 200 of 650 samples deviate, 450 are exact.
        let o = c.overall.unwrap();
        assert_eq!(o.samples, 650);
        assert!((o.share_within_tolerance - 450.0 / 650.0).abs() < 1e-12);

        // Nothing evaluated.
        let c = compare(&t, &crank, &r, &[false; 650], &settings).unwrap();
        assert_eq!(c.verdict, Verdict::NothingEvaluated);
        assert!(c.overall.is_none());
    }

    #[test]
    fn excluded_samples_leave_the_verdict_but_not_the_plateau() {
        // 2 s at 250 N·m; the processed torque is exact except 40 samples (0.50–0.89 s)
        // clamped at +100 N·m.
        let t = times(200);
        let r = vec![250.0; 200];
        let clamped: Vec<bool> = (0..200).map(|k| (50..90).contains(&k)).collect();
        let crank: Vec<f64> = (0..200)
            .map(|k| if clamped[k] { 350.0 } else { 250.0 })
            .collect();
        let s = CompareSettings::default();
        let all = compare(&t, &crank, &r, &[true; 200], &s).unwrap();
        // Mean +20 N·m > 12.5 N·m: fails when the clamped samples count.
        assert_eq!(all.verdict, Verdict::Fail);
        assert_eq!(all.plateaus[0].excluded_samples, 0);
        let c = compare_excluding(&t, &crank, &r, &[true; 200], &clamped, &s).unwrap();
        assert_eq!(c.verdict, Verdict::Pass);
        assert_eq!(c.plateaus.len(), 1);
        let p = &c.plateaus[0];
        assert_eq!((p.plateau.start_index, p.plateau.end_index), (0, 199));
        assert_eq!((p.excluded_samples, p.stats.samples), (40, 160));
        assert_eq!(p.stats.max_abs_deviation_nm, 0.0);
        assert_eq!(c.overall.unwrap().samples, 160);
        // Every sample excluded: the plateau is not judged.
        let c = compare_excluding(&t, &crank, &r, &[true; 200], &[true; 200], &s).unwrap();
        assert_eq!((c.plateaus.len(), c.excluded_plateaus), (0, 1));
        assert_eq!(c.verdict, Verdict::NothingEvaluated);
        assert!(compare_excluding(&t, &crank, &r, &[true; 200], &[true; 3], &s).is_err());
    }

    #[test]
    fn overall_statistics_hand_values() {
        // Deviations 1, −3 with references 10, 20: mean −1, RMS √5, max 3; relative 0.1, −0.15.
        let a = compare_sample(11.0, 10.0, 0.05, 0.0);
        let b = compare_sample(17.0, 20.0, 0.05, 0.0);
        let s = DeviationStats::of([&a, &b]).unwrap();
        assert_eq!(s.samples, 2);
        assert!((s.mean_deviation_nm + 1.0).abs() < 1e-15);
        assert!((s.rms_deviation_nm - 5.0_f64.sqrt()).abs() < 1e-15);
        assert_eq!(s.max_abs_deviation_nm, 3.0);
        assert!((s.mean_relative_deviation + 0.025).abs() < 1e-15);
        assert!((s.max_abs_relative_deviation - 0.15).abs() < 1e-15);
        assert_eq!(s.share_within_tolerance, 0.0);
    }
}
