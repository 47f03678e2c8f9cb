//! Aligning signals recorded at different rates to one evenly sampled time base.
//!
//! The rules (also in `docs/mdf4.md`, and implemented independently in numpy by the tests):
//!
//! 1. **Span**: from the latest first sample to the earliest last sample of all signals.
//! 2. **Time base**: `t_k = t_start + k / rate_hz` for `k = 0, 1, …` while
//!    `k ≤ floor((t_end − t_start) · rate_hz + 1e-9)`.
//! 3. **Continuous signals** are first smoothed by a centred moving average over `2h + 1`
//!    samples, `h = floor(r / 2)` with `r` = the output step over the signal's mean step (no
//!    smoothing while `h = 0`, i.e. unless the signal is at least twice as fast); the window
//!    is cut at the signal's ends; invalid (NaN) samples are left out of the mean, and an
//!    invalid sample stays invalid. Then each `t_k` is linearly interpolated between the
//!    samples at or before and after it (`t_k` on a sample takes that sample); it is invalid
//!    when either of them is.
//! 4. **Discrete signals** (gear, lock-up, flags) take the value of the last sample at or
//!    before `t_k` — never a later one — invalid if that sample is.

/// How a signal is carried to the new time base.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Continuous,
    Discrete,
}

/// The span common to all signals, `(start, end)` \[s\], from their time vectors; `None` when
/// a signal is empty or the signals do not overlap.
pub fn common_span<'a>(times: impl IntoIterator<Item = &'a [f64]>) -> Option<(f64, f64)> {
    let mut span: Option<(f64, f64)> = None;
    for t in times {
        let (first, last) = (*t.first()?, *t.last()?);
        span = Some(match span {
            None => (first, last),
            Some((s, e)) => (s.max(first), e.min(last)),
        });
    }
    span.filter(|(s, e)| s <= e)
}

/// The time base of rule 2.
pub fn time_base(start_s: f64, end_s: f64, rate_hz: f64) -> Vec<f64> {
    let count = ((end_s - start_s) * rate_hz + 1e-9).floor() as usize + 1;
    (0..count).map(|k| start_s + k as f64 / rate_hz).collect()
}

/// `values` (at `time_s`, ascending) carried to `base` by the rule of `kind`; `base` must lie
/// inside the signal's span.
pub fn resample(
    time_s: &[f64],
    values: &[f64],
    kind: Kind,
    base: &[f64],
    rate_hz: f64,
) -> Vec<f64> {
    if time_s.is_empty() {
        return vec![f64::NAN; base.len()];
    }
    match kind {
        Kind::Discrete => base
            .iter()
            .map(|&t| {
                let i = time_s.partition_point(|&s| s <= t);
                if i == 0 { f64::NAN } else { values[i - 1] }
            })
            .collect(),
        Kind::Continuous => {
            let half = smoothing_half_width(time_s, rate_hz);
            let mut out = Vec::with_capacity(base.len());
            // The base ascends, so the sample index only moves forward.
            let mut i = 0;
            for &t in base {
                while i + 1 < time_s.len() && time_s[i + 1] <= t {
                    i += 1;
                }
                let last = time_s.len() - 1;
                let value = if t < time_s[0] || t > time_s[last] {
                    f64::NAN
                } else if time_s[i] == t {
                    smoothed(values, i, half)
                } else {
                    let (a, b) = (smoothed(values, i, half), smoothed(values, i + 1, half));
                    let slope = (b - a) / (time_s[i + 1] - time_s[i]);
                    a + slope * (t - time_s[i])
                };
                out.push(value);
            }
            out
        }
    }
}

/// `h` of rule 3 for a signal at `time_s` carried to `rate_hz`.
pub fn smoothing_half_width(time_s: &[f64], rate_hz: f64) -> usize {
    let n = time_s.len();
    if n < 2 {
        return 0;
    }
    let mean_step = (time_s[n - 1] - time_s[0]) / (n - 1) as f64;
    let ratio = (1.0 / rate_hz) / mean_step;
    if ratio.is_finite() && ratio >= 2.0 {
        (ratio / 2.0).floor() as usize
    } else {
        0
    }
}

/// The moving average of rule 3 at sample `i` (the sample itself when `half` is 0).
fn smoothed(values: &[f64], i: usize, half: usize) -> f64 {
    let centre = values[i];
    if half == 0 || centre.is_nan() {
        return centre;
    }
    let window = &values[i.saturating_sub(half)..(i + half + 1).min(values.len())];
    let (sum, count) = window
        .iter()
        .filter(|v| !v.is_nan())
        .fold((0.0, 0usize), |(s, c), &v| (s + v, c + 1));
    sum / count as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn span_is_the_overlap() {
        let a = [0.0, 1.0, 2.0];
        let b = [0.5, 3.0];
        assert_eq!(common_span([&a[..], &b[..]]), Some((0.5, 2.0)));
        assert_eq!(common_span([&a[..], &[5.0][..]]), None);
    }

    #[test]
    fn time_base_includes_the_end() {
        assert_eq!(time_base(1.0, 1.02, 100.0), vec![1.0, 1.01, 1.02]);
    }

    #[test]
    fn discrete_signals_never_look_ahead() {
        let t = [0.0, 0.1, 0.2];
        let v = [1.0, 2.0, 3.0];
        let base = [0.0, 0.05, 0.1, 0.19, 0.2];
        assert_eq!(
            resample(&t, &v, Kind::Discrete, &base, 20.0),
            vec![1.0, 1.0, 2.0, 2.0, 3.0]
        );
    }

    #[test]
    fn continuous_signals_interpolate_and_smooth_when_decimated() {
        // Same rate: plain interpolation.
        let t = [0.0, 1.0, 2.0];
        let v = [0.0, 10.0, 30.0];
        assert_eq!(
            resample(&t, &v, Kind::Continuous, &[0.5, 1.5, 2.0], 1.0),
            vec![5.0, 20.0, 30.0]
        );
        // Four times faster: h = 2, a 5-sample mean (cut at the ends).
        let t: Vec<f64> = (0..9).map(|k| k as f64 * 0.25).collect();
        let v = [0.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0, 0.0];
        assert_eq!(smoothing_half_width(&t, 1.0), 2);
        let out = resample(&t, &v, Kind::Continuous, &[0.0, 1.0, 2.0], 1.0);
        assert_eq!(out, vec![0.0, 2.0, 0.0]);
        // An invalid sample makes its neighbours' interval invalid, and is left out of means.
        let v = [0.0, 0.0, f64::NAN, 0.0, 10.0, 0.0, 0.0, 0.0, 0.0];
        let out = resample(&t, &v, Kind::Continuous, &[0.5, 0.6, 1.0], 1.0);
        assert!(out[0].is_nan() && out[1].is_nan());
        assert_eq!(out[2], 2.5);
    }
}
