//! Delay between the reference torque (ECM signal) and the processed crankshaft torque, by
//! cross-correlation with parabolic sub-sample refinement.
//!
//! Sign convention: a **positive delay means the reference arrives later** than the processed
//! torque, `τ_ref[n] ≈ τ_crank[n − D]` (the CAN transport delay of the ECM signal gives a
//! positive delay).
//!
//! With `a = τ_ref`, `b = τ_crank` (N samples each) and `M = L_max` the largest lag searched,
//! the correlation at integer lag `L` is the Pearson coefficient of the shifted reference
//! against one fixed central window of the processed torque, both means removed per window:
//!
//! ```text
//! r(L) = Σ_n (a[n+L] − ā_L)(b[n] − b̄) / √(Σ_n (a[n+L] − ā_L)² · Σ_n (b[n] − b̄)²),
//! n = M … N−M−1,   L = −M … M
//! ```
//!
//! Every lag sums the same number of products over the same processed samples, so the curve
//! `r(L)` carries no bias from a changing overlap (a plain overlap-normalized correlation of a
//! non-stationary torque trace was found skewed by about 0.01 sample per sample of delay).
//! Direct O(N·M) sums, deterministic; `r` lies in [−1, 1]. The integer
//! peak `L*` is refined by the vertex of the parabola through `r(L*−1), r(L*), r(L*+1)`:
//! `δ = ½·(r₋ − r₊)/(r₋ − 2r₀ + r₊)`, `D = L* + δ` samples, `D/f_s` seconds. At the ends of
//! the lag range no refinement is made and the estimate is flagged.

use thiserror::Error;

/// Why a delay could not be estimated.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DelayError {
    /// The two signals differ in length.
    #[error("reference has {reference} samples but processed torque has {processed}")]
    LengthMismatch { reference: usize, processed: usize },
    /// Too few samples for the lag range.
    #[error("delay estimation over ±{max_lag} samples needs at least {min_len} samples, got {len}")]
    TooShort {
        len: usize,
        max_lag: usize,
        min_len: usize,
    },
    /// Bad maximum lag or sample rate.
    #[error("{name} must be a positive finite number, got {value}")]
    InvalidParameter { name: &'static str, value: f64 },
    /// A sample is NaN or infinite.
    #[error("{signal} sample {index} is not finite ({value})")]
    NonFinite {
        signal: &'static str,
        index: usize,
        value: f64,
    },
    /// A signal is constant: no correlation can be formed.
    #[error("{signal} is constant: its correlation is undefined")]
    Constant { signal: &'static str },
}

/// The estimated delay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayEstimate {
    /// Delay [s]; positive = the reference arrives later than the processed torque.
    pub delay_s: f64,
    /// The same in samples (sub-sample refined).
    pub delay_samples: f64,
    /// The integer lag of the correlation peak [samples].
    pub peak_lag_samples: i64,
    /// Correlation coefficient at the integer peak, in [−1, 1].
    pub correlation: f64,
    /// The peak lies at the end of the lag range (the true delay may be larger; unrefined).
    pub at_lag_limit: bool,
}

fn check_finite(signal: &'static str, x: &[f64]) -> Result<(), DelayError> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(DelayError::NonFinite {
            signal,
            index,
            value: x[index],
        }),
        None => Ok(()),
    }
}

fn demeaned(signal: &'static str, x: &[f64]) -> Result<Vec<f64>, DelayError> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let out: Vec<f64> = x.iter().map(|v| v - mean).collect();
    if out.iter().all(|&v| v == 0.0) {
        return Err(DelayError::Constant { signal });
    }
    Ok(out)
}

/// Lags correlated together in one pass over the window: their sums are independent chains,
/// so they run side by side; each lag's sums still add their terms in window order.
const LAGS_PER_PASS: usize = 8;

/// The processed torque's part of every `r(L)`: `y[n] = b[n] − b̄` over the central window
/// `n = M … N−M−1` and `Σ y²` (the same for every lag).
fn processed_window(b: &[f64], max_lag: usize) -> (Vec<f64>, f64) {
    let window = &b[max_lag..b.len() - max_lag];
    let mean = window.iter().copied().sum::<f64>() / window.len() as f64;
    let y: Vec<f64> = window.iter().map(|&v| v - mean).collect();
    let mut yy = 0.0;
    for &v in &y {
        yy += v * v;
    }
    (y, yy)
}

/// `r(L)` of the module documentation for the `K` lags whose shifted windows of `a` start at
/// `a[first..]`, `a[first + 1..]`, …: each window's mean, then `Σ x·y` and `Σ x²` of
/// `x = a[n+L] − ā_L`, every sum in window order.
fn correlations<const K: usize>(a: &[f64], y: &[f64], yy: f64, first: usize) -> [f64; K] {
    let len = y.len();
    // Row `i` of `lanes` holds `a[first + i + k]` for the K lags `k`: sample `i` of every window.
    let lanes = || a[first..first + len + K - 1].windows(K);
    // `Sum for f64` starts from −0.0; so do these sums.
    let mut sums = [-0.0; K];
    for row in lanes() {
        for (sum, &v) in sums.iter_mut().zip(row) {
            *sum += v;
        }
    }
    let means = sums.map(|s| s / len as f64);
    let (mut xy, mut xx) = ([0.0; K], [0.0; K]);
    for (row, &yi) in lanes().zip(y) {
        for k in 0..K {
            let x = row[k] - means[k];
            xy[k] += x * yi;
            xx[k] += x * x;
        }
    }
    std::array::from_fn(|k| {
        let denominator = (xx[k] * yy).sqrt();
        if denominator > 0.0 {
            xy[k] / denominator
        } else {
            0.0
        }
    })
}

/// `r(L)` for `L = −M … M` (index `L + M`).
fn correlation_curve(a: &[f64], b: &[f64], max_lag: usize) -> Vec<f64> {
    let (y, yy) = processed_window(b, max_lag);
    let lags = 2 * max_lag + 1;
    let mut r = Vec::with_capacity(lags);
    // The window of lag `L` starts at `a[M + L]`: lag index `j = L + M` starts at `a[j]`.
    let mut j = 0;
    while j + LAGS_PER_PASS <= lags {
        r.extend(correlations::<LAGS_PER_PASS>(a, &y, yy, j));
        j += LAGS_PER_PASS;
    }
    for j in j..lags {
        r.extend(correlations::<1>(a, &y, yy, j));
    }
    r
}

/// The longest run of consecutive indices `k < len` for which `ok(k)` holds (the first of
/// equally long runs), or `None` if there is none: the stretch a delay is estimated on.
pub fn longest_run(len: usize, ok: impl Fn(usize) -> bool) -> Option<std::ops::Range<usize>> {
    let mut best: Option<std::ops::Range<usize>> = None;
    let mut start = None;
    for k in 0..=len {
        match (k < len && ok(k), start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                if best.as_ref().is_none_or(|r| k - s > r.len()) {
                    best = Some(s..k);
                }
                start = None;
            }
            _ => {}
        }
    }
    best
}

/// Estimates the delay of `reference` against `processed` (same length, sampled at
/// `sample_rate_hz`) over lags up to `max_lag_s` either way.
pub fn estimate_delay(
    reference: &[f64],
    processed: &[f64],
    sample_rate_hz: f64,
    max_lag_s: f64,
) -> Result<DelayEstimate, DelayError> {
    if reference.len() != processed.len() {
        return Err(DelayError::LengthMismatch {
            reference: reference.len(),
            processed: processed.len(),
        });
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(DelayError::InvalidParameter {
            name: "sample rate [Hz]",
            value: sample_rate_hz,
        });
    }
    if !(max_lag_s.is_finite() && max_lag_s > 0.0) {
        return Err(DelayError::InvalidParameter {
            name: "maximum lag [s]",
            value: max_lag_s,
        });
    }
    let max_lag = ((max_lag_s * sample_rate_hz).round() as usize).max(1);
    let n = reference.len();
    // The central window (N − 2M samples) is at least 2M + 1 samples long.
    let min_len = 4 * max_lag + 1;
    if n < min_len {
        return Err(DelayError::TooShort {
            len: n,
            max_lag,
            min_len,
        });
    }
    check_finite("reference", reference)?;
    check_finite("processed", processed)?;
    let a = demeaned("reference", reference)?;
    let b = demeaned("processed", processed)?;
    let (a, b) = (a.as_slice(), b.as_slice());

    let r = correlation_curve(a, b, max_lag);
    let mut peak = 0;
    for (i, &v) in r.iter().enumerate() {
        if v > r[peak] {
            peak = i;
        }
    }
    let at_lag_limit = peak == 0 || peak == r.len() - 1;
    let mut delta = 0.0;
    if !at_lag_limit {
        let (rm, r0, rp) = (r[peak - 1], r[peak], r[peak + 1]);
        let curvature = rm - 2.0 * r0 + rp;
        if curvature < 0.0 {
            delta = (0.5 * (rm - rp) / curvature).clamp(-0.5, 0.5);
        }
    }
    let peak_lag_samples = peak as i64 - max_lag as i64;
    let delay_samples = peak_lag_samples as f64 + delta;
    Ok(DelayEstimate {
        delay_s: delay_samples / sample_rate_hz,
        delay_samples,
        peak_lag_samples,
        correlation: r[peak],
        at_lag_limit,
    })
}

/// `x` advanced by `delay_samples` (may be fractional or negative): `y[n] = x(n + D)` by
/// linear interpolation between samples, holding the first and last sample beyond the ends.
/// Advancing the reference by its estimated delay aligns it with the processed torque.
pub fn advance(x: &[f64], delay_samples: f64) -> Vec<f64> {
    let n = x.len();
    if n == 0 {
        return Vec::new();
    }
    let last = (n - 1) as f64;
    (0..n)
        .map(|i| {
            let pos = (i as f64 + delay_samples).clamp(0.0, last);
            let lo = pos.floor();
            let frac = pos - lo;
            let lo = lo as usize;
            if lo + 1 < n {
                x[lo] + frac * (x[lo + 1] - x[lo])
            } else {
                x[lo]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn longest_run_is_the_first_of_the_longest() {
        let mask = [true, true, false, true, true, false, true];
        assert_eq!(longest_run(mask.len(), |k| mask[k]), Some(0..2));
        let mask = [false, true, false, true, true, true];
        assert_eq!(longest_run(mask.len(), |k| mask[k]), Some(3..6));
        assert_eq!(longest_run(3, |_| false), None);
        assert_eq!(longest_run(0, |_| true), None);
    }
    use std::f64::consts::PI;

    /// `r(L)` exactly as the module documentation writes it, one lag at a time: the reference
    /// the lag-parallel sums must reproduce bit for bit.
    fn correlation_at(a: &[f64], b: &[f64], lag: i64, max_lag: usize) -> f64 {
        let n = a.len();
        let range = max_lag..n - max_lag;
        let len = range.len() as f64;
        let shifted = |i: usize| a[(i as i64 + lag) as usize];
        let mean_a = range.clone().map(shifted).sum::<f64>() / len;
        let mean_b = range.clone().map(|i| b[i]).sum::<f64>() / len;
        let (mut ab, mut aa, mut bb) = (0.0, 0.0, 0.0);
        for i in range {
            let x = shifted(i) - mean_a;
            let y = b[i] - mean_b;
            ab += x * y;
            aa += x * x;
            bb += y * y;
        }
        let denominator = (aa * bb).sqrt();
        if denominator > 0.0 {
            ab / denominator
        } else {
            0.0
        }
    }

    fn assert_curve_is_the_per_lag_sums(a: &[f64], b: &[f64], max_lag: usize) {
        let curve = correlation_curve(a, b, max_lag);
        assert_eq!(curve.len(), 2 * max_lag + 1);
        for (j, r) in curve.iter().enumerate() {
            let expected = correlation_at(a, b, j as i64 - max_lag as i64, max_lag);
            assert_eq!(
                r.to_bits(),
                expected.to_bits(),
                "lag index {j}: {r} vs {expected}"
            );
        }
    }

    #[test]
    fn the_curve_is_bit_identical_to_the_per_lag_sums() {
        // Lag counts below, at and around multiples of the lanes; a constant window (r = 0).
        let x: Vec<f64> = (0..700).map(|i| torque(i as f64 / 100.0)).collect();
        let z: Vec<f64> = (0..700).map(|i| torque((i as f64 - 3.3) / 100.0)).collect();
        for max_lag in [1, 3, 4, 7, 50] {
            assert_curve_is_the_per_lag_sums(&z, &x, max_lag);
        }
        let mut flat = x.clone();
        flat[10..690].fill(5.0);
        assert_curve_is_the_per_lag_sums(&x, &flat, 10);
    }

    proptest::proptest! {
        #[test]
        fn random_signals_give_the_per_lag_sums(
            a in proptest::collection::vec(-1e3f64..1e3, 60..160),
            seed in proptest::prelude::any::<u64>(),
            max_lag in 1usize..15,
        ) {
            // b: a different sequence of the same length (an LCG over the seed).
            let mut state = seed;
            let b: Vec<f64> = a
                .iter()
                .map(|_| {
                    state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
                    (state >> 11) as f64 / (1u64 << 53) as f64 * 200.0 - 100.0
                })
                .collect();
            let max_lag = max_lag.min((a.len() - 1) / 4);
            assert_curve_is_the_per_lag_sums(&a, &b, max_lag);
        }
    }

    /// A smooth test torque [N·m] at time `t` [s]: three incommensurate sines and a smooth step.
    fn torque(t: f64) -> f64 {
        200.0
            + 40.0 * (2.0 * PI * 0.31 * t).sin()
            + 25.0 * (2.0 * PI * 0.83 * t + 0.5).sin()
            + 10.0 * (2.0 * PI * 2.1 * t + 1.3).sin()
            + 60.0 * (1.0 + ((t - 4.0) / 0.3).tanh())
    }

    #[test]
    fn recovers_a_fractional_delay_of_3_4_samples() {
        let fs = 100.0;
        let d = 3.4; // samples: the reference is the torque 34 ms late
        let processed: Vec<f64> = (0..1000).map(|i| torque(i as f64 / fs)).collect();
        let reference: Vec<f64> = (0..1000).map(|i| torque((i as f64 - d) / fs)).collect();
        let e = estimate_delay(&reference, &processed, fs, 0.2).unwrap();
        assert_eq!(e.peak_lag_samples, 3);
        // Wanted: within 0.1 sample; the parabola on this smooth trace does far better.
        assert!((e.delay_samples - d).abs() < 0.01, "{e:?}");
        assert!((e.delay_s - 0.034).abs() < 0.001);
        assert!(e.correlation > 0.99 && !e.at_lag_limit);
        // Swapped roles: the reference leads, negative delay.
        let e = estimate_delay(&processed, &reference, fs, 0.2).unwrap();
        assert!((e.delay_samples + d).abs() < 0.01, "{e:?}");
    }

    #[test]
    fn recovers_delays_under_measurement_noise() {
        // Independent deterministic noise of ±3 N·m on both signals (two incommensurate
        // sequences), a 30 ms CAN-like delay and a 7.25-sample one.
        let noise = |i: usize, k: f64| 3.0 * ((i as f64 * k).sin() * 43758.5453).fract();
        let fs = 100.0;
        for d in [3.0, 7.25] {
            let processed: Vec<f64> = (0..2000)
                .map(|i| torque(i as f64 / fs) + noise(i, 12.9898))
                .collect();
            let reference: Vec<f64> = (0..2000)
                .map(|i| torque((i as f64 - d) / fs) + noise(i, 78.233))
                .collect();
            let e = estimate_delay(&reference, &processed, fs, 0.5).unwrap();
            assert!((e.delay_samples - d).abs() < 0.1, "{d}: {e:?}");
            assert!(e.correlation > 0.98, "{e:?}");
        }
    }

    #[test]
    fn advancing_by_the_delay_aligns_the_signals() {
        let fs = 100.0;
        let processed: Vec<f64> = (0..600).map(|i| torque(i as f64 / fs)).collect();
        let reference: Vec<f64> = (0..600).map(|i| torque((i as f64 - 2.5) / fs)).collect();
        let aligned = advance(&reference, 2.5);
        // Inside the record the aligned reference is the processed torque up to the linear
        // interpolation error |f''|·h²/8: |f''| ≤ 40·(2π·0.31)² + 25·(2π·0.83)² + 10·(2π·2.1)²
        // + 60·0.77/0.3² ≈ 152 + 680 + 1741 + 513 < 3100 N·m/s², h = 0.01 s: < 0.04 N·m.
        for i in 10..590 {
            assert!((aligned[i] - processed[i]).abs() < 0.04, "{i}");
        }
        // Hand values: x = [0, 10, 20], advanced by 0.5 → [5, 15, 20 (held)].
        assert_eq!(advance(&[0.0, 10.0, 20.0], 0.5), vec![5.0, 15.0, 20.0]);
        assert_eq!(advance(&[0.0, 10.0, 20.0], -1.0), vec![0.0, 0.0, 10.0]);
    }

    #[test]
    fn peak_at_lag_limit_is_flagged() {
        let fs = 100.0;
        let processed: Vec<f64> = (0..800).map(|i| torque(i as f64 / fs)).collect();
        let reference: Vec<f64> = (0..800).map(|i| torque((i as f64 - 20.0) / fs)).collect();
        // Searching only ±5 samples for a 20-sample delay: the peak sits at the limit.
        let e = estimate_delay(&reference, &processed, fs, 0.05).unwrap();
        assert!(e.at_lag_limit);
        assert_eq!(e.peak_lag_samples, 5);
    }

    #[test]
    fn bad_input_is_refused() {
        let x = vec![1.0, 2.0, 3.0, 2.0, 1.0];
        assert!(matches!(
            estimate_delay(&x, &x[..4], 100.0, 0.01),
            Err(DelayError::LengthMismatch { .. })
        ));
        assert!(matches!(
            estimate_delay(&x, &x, 100.0, 0.1),
            Err(DelayError::TooShort { min_len: 41, .. })
        ));
        assert!(matches!(
            estimate_delay(&x, &[4.0; 5], 100.0, 0.01),
            Err(DelayError::Constant {
                signal: "processed"
            })
        ));
        let e = estimate_delay(&x, &x, 100.0, -1.0).unwrap_err();
        assert!(e.to_string().contains("maximum lag"), "{e}");
    }
}
