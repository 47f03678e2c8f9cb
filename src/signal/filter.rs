//! Butterworth low-pass filters as cascaded second-order sections (stage 1).
//!
//! Design ([`butter_lowpass`]) follows `scipy.signal.butter(order, cutoff_hz, btype='low',
//! fs=sample_rate_hz, output='sos')` step by step, so the coefficients agree with scipy to a
//! few units in the last place:
//!
//! 1. analog prototype poles `p_m = −exp(jπm / 2N)`, `m = −N+1, −N+3, …, N−1` (unit cutoff);
//! 2. pre-warping: normalized cutoff `W = f_c / (f_s/2)`, warped analog cutoff
//!    `ω_a = 4·tan(πW/2)` (the bilinear transform at `f_s = 2`), poles scaled `p ← ω_a·p`,
//!    gain `k = ω_a^N`;
//! 3. bilinear transform `z = (4 + p)/(4 − p)`, all N zeros at `z = −1`,
//!    `k ← k·Re(1 / Π(4 − p))`;
//! 4. zpk → second-order sections with scipy's `'nearest'` pairing: for odd orders a pole and a
//!    zero at the origin are appended; the pole closest to the unit circle goes into the last
//!    section together with the zero nearest to it, and so on backwards; the gain multiplies the
//!    numerator of the first section. A first-order section therefore looks like
//!    `b = [b0, b1, 0]`, `a = [1, a1, 0]`.
//!
//! Each section is `H_s(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)` and is run in
//! transposed direct form II with exactly scipy's `sosfilt` arithmetic:
//!
//! ```text
//! y  = b0·x + z0
//! z0 = b1·x − a1·y + z1
//! z1 = b2·x − a2·y
//! ```
//!
//! * Causal filtering ([`Sos::filter_causal`], [`SosState`]) starts from the steady state of the
//!   first sample (`sosfilt_zi(sos)·x[0]`), so a constant input gives a constant output from the
//!   first sample on.
//! * Zero-phase filtering ([`Sos::filtfilt`]) is `scipy.signal.sosfiltfilt(sos, x)` with default
//!   arguments: odd extension of `padlen = 3·(2·n_sections + 1 − min(#{b2 = 0}, #{a2 = 0}))`
//!   samples at both ends, forward pass from `zi·ext[0]`, backward pass from `zi·y[last]`, then
//!   the padding is cut off. The signal must be longer than `padlen`.
//!
//! A non-finite input sample propagates into the state and every later output (as in scipy);
//! callers hold the last valid value instead of feeding NaN.

use nalgebra::Complex;
use thiserror::Error;

type C64 = Complex<f64>;

/// Why a filter could not be designed or run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FilterError {
    /// The order is zero.
    #[error("filter.order must be at least 1, got {order}")]
    InvalidOrder { order: usize },
    /// The sample rate is not a positive finite number.
    #[error("sample rate must be a positive finite number of Hz, got {sample_rate_hz} Hz")]
    InvalidSampleRate { sample_rate_hz: f64 },
    /// The cutoff is not strictly between 0 and the Nyquist frequency.
    #[error(
        "filter.cutoffFrequency must be greater than 0 Hz and below the Nyquist frequency \
         {nyquist_hz} Hz (half the sample rate), got {cutoff_hz} Hz"
    )]
    InvalidCutoff { cutoff_hz: f64, nyquist_hz: f64 },
    /// The signal is too short for the odd extension of zero-phase filtering.
    #[error(
        "signal of {len} samples is too short for zero-phase filtering: it must be longer than \
         the pad length {padlen}, i.e. at least {min_len} samples"
    )]
    SignalTooShort {
        len: usize,
        padlen: usize,
        min_len: usize,
    },
    /// The design overflowed (a very high order): the coefficients are not finite.
    #[error(
        "a Butterworth filter of filter.order {order} at {cutoff_hz} Hz for {sample_rate_hz} Hz \
         samples has non-finite coefficients; use a lower filter.order"
    )]
    DesignOverflow {
        order: usize,
        cutoff_hz: f64,
        sample_rate_hz: f64,
    },
    /// A section given by coefficients is not normalized or not finite.
    #[error("section {index}: {reason}")]
    InvalidSection { index: usize, reason: String },
    /// A saved filter state has the wrong length or non-finite values.
    #[error("filter state: {reason}")]
    InvalidState { reason: String },
}

/// One second-order section `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`; `a[0]` is 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Numerator `[b0, b1, b2]`.
    pub b: [f64; 3],
    /// Denominator `[1, a1, a2]`.
    pub a: [f64; 3],
}

impl Section {
    /// The section as scipy's row `[b0, b1, b2, a0, a1, a2]`.
    pub fn to_row(&self) -> [f64; 6] {
        [
            self.b[0], self.b[1], self.b[2], self.a[0], self.a[1], self.a[2],
        ]
    }

    /// `H(1)`: the gain at zero frequency.
    pub fn dc_gain(&self) -> f64 {
        (self.b[0] + self.b[1] + self.b[2]) / (self.a[0] + self.a[1] + self.a[2])
    }
}

/// A cascade of second-order sections (scipy's `sos` array, one [`Section`] per row).
#[derive(Debug, Clone, PartialEq)]
pub struct Sos {
    sections: Vec<Section>,
}

/// Designs a digital Butterworth low-pass of `order` with cutoff `cutoff_hz` (−3 dB) for
/// samples at `sample_rate_hz`, as `scipy.signal.butter(..., output='sos')` does (see the
/// module documentation for the steps).
pub fn butter_lowpass(
    order: usize,
    cutoff_hz: f64,
    sample_rate_hz: f64,
) -> Result<Sos, FilterError> {
    if order == 0 {
        return Err(FilterError::InvalidOrder { order });
    }
    if !(sample_rate_hz.is_finite() && sample_rate_hz > 0.0) {
        return Err(FilterError::InvalidSampleRate { sample_rate_hz });
    }
    let nyquist_hz = sample_rate_hz / 2.0;
    let wn = cutoff_hz / nyquist_hz;
    if !(wn.is_finite() && wn > 0.0 && wn < 1.0) {
        return Err(FilterError::InvalidCutoff {
            cutoff_hz,
            nyquist_hz,
        });
    }
    let n = order as f64;

    // Analog prototype (scipy `buttap`).
    let prototype: Vec<C64> = (0..order)
        .map(|i| {
            let m = -(order as f64) + 1.0 + 2.0 * i as f64;
            let theta = std::f64::consts::PI * m / (2.0 * n);
            -C64::new(theta.cos(), theta.sin())
        })
        .collect();

    // Pre-warp and scale (scipy `iirfilter` with fs = 2, `lp2lp_zpk`).
    let fs = 2.0;
    let warped = 2.0 * fs * (std::f64::consts::PI * wn / fs).tan();
    let p_analog: Vec<C64> = prototype
        .iter()
        .map(|p| C64::new(warped * p.re, warped * p.im))
        .collect();
    let k_analog = warped.powf(n);

    // Bilinear transform (scipy `bilinear_zpk`).
    let fs2 = C64::new(2.0 * fs, 0.0);
    let poles: Vec<C64> = p_analog.iter().map(|&p| cdiv(fs2 + p, fs2 - p)).collect();
    let zeros: Vec<C64> = vec![C64::new(-1.0, 0.0); order];
    let denominator = p_analog
        .iter()
        .map(|&p| fs2 - p)
        .reduce(cmul)
        .unwrap_or(C64::new(1.0, 0.0));
    let k_digital = k_analog * cdiv(C64::new(1.0, 0.0), denominator).re;

    let sections = zpk2sos_nearest(zeros, poles, k_digital)?;
    if sections
        .iter()
        .any(|s| s.b.iter().chain(&s.a).any(|c| !c.is_finite()))
    {
        return Err(FilterError::DesignOverflow {
            order,
            cutoff_hz,
            sample_rate_hz,
        });
    }
    Ok(Sos { sections })
}

/// Complex product as numpy computes it.
fn cmul(a: C64, b: C64) -> C64 {
    C64::new(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re)
}

/// Complex division as numpy computes it (Smith's algorithm).
fn cdiv(a: C64, b: C64) -> C64 {
    if b.re.abs() >= b.im.abs() {
        let rat = b.im / b.re;
        let scl = 1.0 / (b.re + b.im * rat);
        C64::new((a.re + a.im * rat) * scl, (a.im - a.re * rat) * scl)
    } else {
        let rat = b.re / b.im;
        let scl = 1.0 / (b.im + b.re * rat);
        C64::new((a.re * rat + a.im) * scl, (a.im * rat - a.re) * scl)
    }
}

fn is_real(z: C64) -> bool {
    z.im == 0.0
}

/// scipy `_cplxreal`: one member (positive imaginary part) of each conjugate pair, sorted by
/// real part then by imaginary magnitude, followed by the real values sorted.
fn cplxreal(values: &[C64]) -> Vec<C64> {
    let tol = 100.0 * f64::EPSILON;
    let mut sorted = values.to_vec();
    sorted.sort_by(|a, b| {
        a.re.total_cmp(&b.re)
            .then(a.im.abs().total_cmp(&b.im.abs()))
    });
    let mut complex_upper: Vec<C64> = Vec::new();
    let mut complex_lower: Vec<C64> = Vec::new();
    let mut reals: Vec<C64> = Vec::new();
    for z in sorted {
        if z.im.abs() <= tol * z.norm() {
            reals.push(C64::new(z.re, 0.0));
        } else if z.im > 0.0 {
            complex_upper.push(z);
        } else {
            complex_lower.push(z);
        }
    }
    let mut out: Vec<C64> = complex_upper
        .iter()
        .zip(complex_lower.iter())
        .map(|(&zp, &zn)| {
            let s = zp + zn.conj();
            C64::new(s.re / 2.0, s.im / 2.0)
        })
        .collect();
    out.extend(reals);
    out
}

/// Index of the element closest to the unit circle (first one on ties, as `np.argmin`).
fn idx_worst(p: &[C64], candidates: impl Iterator<Item = usize>) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for i in candidates {
        let d = (1.0 - p[i].norm()).abs();
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

#[derive(Clone, Copy)]
enum Which {
    Real,
    Complex,
    Any,
}

/// scipy `_nearest_real_complex_idx`: the nearest element of `from` to `to` of the wanted kind.
fn nearest_idx(from: &[C64], to: C64, which: Which) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, &z) in from.iter().enumerate() {
        let ok = match which {
            Which::Any => true,
            Which::Real => is_real(z),
            Which::Complex => !is_real(z),
        };
        if !ok {
            continue;
        }
        let d = (z - to).norm();
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
}

/// `np.poly` of up to two roots, real part (the roots are real or a conjugate pair).
fn poly(roots: &[C64]) -> Vec<f64> {
    match roots {
        [] => vec![1.0],
        [r] => vec![1.0, -r.re + 0.0],
        [r1, r2] => {
            let s = -*r2 + -*r1;
            let prod = cmul(-*r1, -*r2);
            // `+ 0.0` turns a −0 (from a root at the origin) into the +0 numpy writes.
            vec![1.0, s.re + 0.0, prod.re + 0.0]
        }
        _ => unreachable!("a section has at most two roots"),
    }
}

/// scipy `_single_zpksos` with unit gain.
fn single_section(zeros: &[C64], poles: &[C64]) -> Section {
    let b = poly(zeros);
    let a = poly(poles);
    let mut row = [0.0; 6];
    row[3 - b.len()..3].copy_from_slice(&b);
    row[6 - a.len()..6].copy_from_slice(&a);
    Section {
        b: [row[0], row[1], row[2]],
        a: [row[3], row[4], row[5]],
    }
}

/// scipy `zpk2sos(z, p, k, pairing='nearest')` for a digital filter.
fn zpk2sos_nearest(z: Vec<C64>, p: Vec<C64>, k: f64) -> Result<Vec<Section>, FilterError> {
    let mut z = z;
    let mut p = p;
    let origin = C64::new(0.0, 0.0);
    while p.len() < z.len() {
        p.push(origin);
    }
    while z.len() < p.len() {
        z.push(origin);
    }
    let n_sections = p.len().div_ceil(2);
    if p.len() % 2 == 1 {
        p.push(origin);
        z.push(origin);
    }
    let mut z = cplxreal(&z);
    let mut p = cplxreal(&p);
    let mut sections = vec![
        Section {
            b: [0.0; 3],
            a: [0.0; 3],
        };
        n_sections
    ];
    let internal = |what: &str| FilterError::InvalidSection {
        index: 0,
        reason: format!("pole/zero pairing failed: {what}"),
    };

    for si in (0..n_sections).rev() {
        let p1_idx = idx_worst(&p, 0..p.len()).ok_or_else(|| internal("no pole left"))?;
        let p1 = p.remove(p1_idx);
        let reals_left = p.iter().filter(|&&x| is_real(x)).count();
        if is_real(p1) && reals_left == 0 {
            // Special case (1): the last remaining real pole.
            let z1_idx =
                nearest_idx(&z, p1, Which::Real).ok_or_else(|| internal("no real zero"))?;
            let z1 = z.remove(z1_idx);
            sections[si] = single_section(&[z1, origin], &[p1, origin]);
        } else if p.len() + 1 == z.len()
            && !is_real(p1)
            && reals_left == 1
            && z.iter().filter(|&&x| is_real(x)).count() == 1
        {
            // Special case (2): must pair with a complex zero.
            let z1_idx =
                nearest_idx(&z, p1, Which::Complex).ok_or_else(|| internal("no complex zero"))?;
            let z1 = z.remove(z1_idx);
            sections[si] = single_section(&[z1, z1.conj()], &[p1, p1.conj()]);
        } else {
            let p2 = if is_real(p1) {
                let real_indices: Vec<usize> = (0..p.len()).filter(|&i| is_real(p[i])).collect();
                let p2_idx = idx_worst(&p, real_indices.into_iter())
                    .ok_or_else(|| internal("no second real pole"))?;
                p.remove(p2_idx)
            } else {
                p1.conj()
            };
            if z.is_empty() {
                sections[si] = single_section(&[], &[p1, p2]);
            } else {
                let z1_idx = nearest_idx(&z, p1, Which::Any).ok_or_else(|| internal("no zero"))?;
                let z1 = z.remove(z1_idx);
                if !is_real(z1) {
                    sections[si] = single_section(&[z1, z1.conj()], &[p1, p2]);
                } else if z.is_empty() {
                    sections[si] = single_section(&[z1], &[p1, p2]);
                } else {
                    let z2_idx =
                        nearest_idx(&z, p1, Which::Real).ok_or_else(|| internal("no real zero"))?;
                    let z2 = z.remove(z2_idx);
                    sections[si] = single_section(&[z1, z2], &[p1, p2]);
                }
            }
        }
    }
    for b in &mut sections[0].b {
        *b *= k;
    }
    Ok(sections)
}

/// `lfilter_zi` of one section: the state `zi` with `zi = A·zi + B` for a unit step, solved by
/// Gaussian elimination with partial pivoting, in LAPACK `gesv`'s order of operations (for low
/// cutoffs `1 + a1 + a2` is tiny and the state is sensitive to rounding).
fn section_zi(s: &Section) -> [f64; 2] {
    let (b, a) = (s.b, s.a);
    // I − companion(a)ᵀ = [[1 + a1, −1], [a2, 1]]
    let m = [[1.0 + a[1], -1.0], [a[2], 1.0]];
    let rhs = [b[1] - a[1] * b[0], b[2] - a[2] * b[0]];
    let (r0, r1, y0, y1) = if m[0][0].abs() >= m[1][0].abs() {
        (m[0], m[1], rhs[0], rhs[1])
    } else {
        (m[1], m[0], rhs[1], rhs[0])
    };
    // LAPACK's getf2 scales the column by the reciprocal of the pivot.
    let l = r1[0] * (1.0 / r0[0]);
    let u11 = r1[1] - l * r0[1];
    let y1 = y1 - l * y0;
    let x1 = y1 / u11;
    let x0 = (y0 - x1 * r0[1]) / r0[0];
    [x0, x1]
}

impl Sos {
    /// A cascade from given sections; each must have `a[0] = 1` and finite coefficients.
    pub fn from_sections(sections: Vec<Section>) -> Result<Sos, FilterError> {
        if sections.is_empty() {
            return Err(FilterError::InvalidSection {
                index: 0,
                reason: "a filter needs at least one section".into(),
            });
        }
        for (index, s) in sections.iter().enumerate() {
            if s.b.iter().chain(s.a.iter()).any(|c| !c.is_finite()) {
                return Err(FilterError::InvalidSection {
                    index,
                    reason: format!("coefficients must be finite, got {:?}", s.to_row()),
                });
            }
            if s.a[0] != 1.0 {
                return Err(FilterError::InvalidSection {
                    index,
                    reason: format!("a0 must be 1, got {}", s.a[0]),
                });
            }
        }
        Ok(Sos { sections })
    }

    /// The sections, first applied first.
    pub fn sections(&self) -> &[Section] {
        &self.sections
    }

    /// Number of sections.
    pub fn len(&self) -> usize {
        self.sections.len()
    }

    /// Always false: a cascade has at least one section.
    pub fn is_empty(&self) -> bool {
        self.sections.is_empty()
    }

    /// The steady state of a unit step per section (`scipy.signal.sosfilt_zi`): the state in
    /// which a constant input 1 gives a constant output of the cascade.
    pub fn steady_state(&self) -> Vec<[f64; 2]> {
        let mut scale = 1.0;
        self.sections
            .iter()
            .map(|s| {
                let zi = section_zi(s);
                let out = [scale * zi[0], scale * zi[1]];
                scale *= (s.b[0] + s.b[1] + s.b[2]) / (s.a[0] + s.a[1] + s.a[2]);
                out
            })
            .collect()
    }

    /// Causal filtering from the steady state of the first sample:
    /// `sosfilt(sos, x, zi=sosfilt_zi(sos)·x[0])`. An empty input gives an empty output.
    pub fn filter_causal(&self, x: &[f64]) -> Vec<f64> {
        let Some(&x0) = x.first() else {
            return Vec::new();
        };
        let mut state = SosState::steady(self, x0);
        x.iter().map(|&v| state.step(self, v)).collect()
    }

    /// The pad length of [`Sos::filtfilt`]: `3·(2·n_sections + 1 − min(#{b2 = 0}, #{a2 = 0}))`.
    pub fn padlen(&self) -> usize {
        let zero_b2 = self.sections.iter().filter(|s| s.b[2] == 0.0).count();
        let zero_a2 = self.sections.iter().filter(|s| s.a[2] == 0.0).count();
        3 * (2 * self.sections.len() + 1 - zero_b2.min(zero_a2))
    }

    /// Zero-phase forward-backward filtering, `scipy.signal.sosfiltfilt(sos, x)` with default
    /// arguments. Fails when `x` is not longer than [`Sos::padlen`].
    pub fn filtfilt(&self, x: &[f64]) -> Result<Vec<f64>, FilterError> {
        let edge = self.padlen();
        if x.len() <= edge {
            return Err(FilterError::SignalTooShort {
                len: x.len(),
                padlen: edge,
                min_len: edge + 1,
            });
        }
        let n = x.len();
        // Odd extension: 2·x[0] − x[edge..1], x, 2·x[n−1] − x[n−2..n−2−edge].
        let mut ext = Vec::with_capacity(n + 2 * edge);
        ext.extend((1..=edge).rev().map(|i| 2.0 * x[0] - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=edge).map(|i| 2.0 * x[n - 1] - x[n - 1 - i]));

        let mut state = SosState::steady(self, ext[0]);
        for v in ext.iter_mut() {
            *v = state.step(self, *v);
        }
        let y_last = ext[ext.len() - 1];
        let mut state = SosState::steady(self, y_last);
        for v in ext.iter_mut().rev() {
            *v = state.step(self, *v);
        }
        Ok(ext[edge..edge + n].to_vec())
    }
}

/// Several signals filtered side by side: `C` interleaved columns, one row per sample, each
/// column with its own cascade state (the same arithmetic as [`SosState::step`]).
struct RowStates<'a, const C: usize> {
    sections: &'a [Section],
    /// `[z0 of every column, z1 of every column]` per section: the columns side by side, so
    /// that a section steps all of them with the same instructions (vector lanes).
    z: Vec<[[f64; C]; 2]>,
}

impl<'a, const C: usize> RowStates<'a, C> {
    /// The steady state of each column for its constant input `x0[c]`
    /// (`sosfilt_zi(sos)·x0[c]`, as [`SosState::steady`]).
    fn steady(sos: &'a Sos, x0: &[f64; C]) -> Self {
        let z = sos
            .steady_state()
            .iter()
            .map(|zi| [x0.map(|x| zi[0] * x), x0.map(|x| zi[1] * x)])
            .collect();
        Self {
            sections: &sos.sections,
            z,
        }
    }

    /// Filters the rows in the order given, in place.
    fn run<'r>(&mut self, rows: impl Iterator<Item = &'r mut [f64; C]>) {
        // The usual cascades (orders 1 to 6) with their states in locals for the whole run.
        let sections = self.sections;
        let z = self.z.as_mut_slice();
        if let (Ok(s), Ok(z)) = (<&[Section; 1]>::try_from(sections), z.try_into()) {
            run_fixed::<C, 1>(s, z, rows);
        } else if let (Ok(s), Ok(z)) = (<&[Section; 2]>::try_from(sections), z.try_into()) {
            run_fixed::<C, 2>(s, z, rows);
        } else if let (Ok(s), Ok(z)) = (<&[Section; 3]>::try_from(sections), z.try_into()) {
            run_fixed::<C, 3>(s, z, rows);
        } else {
            for row in rows {
                for (s, z) in sections.iter().zip(z.iter_mut()) {
                    section_step(s, z, row);
                }
            }
        }
    }
}

/// [`RowStates::run`] for a cascade of `S` sections.
#[inline(always)]
fn run_fixed<'r, const C: usize, const S: usize>(
    sections: &[Section; S],
    z: &mut [[[f64; C]; 2]; S],
    rows: impl Iterator<Item = &'r mut [f64; C]>,
) {
    let mut state = *z;
    for row in rows {
        for (s, z) in sections.iter().zip(state.iter_mut()) {
            section_step(s, z, row);
        }
    }
    *z = state;
}

/// One section of the cascade on every column of a row (transposed direct form II, as
/// [`SosState::step`]).
#[inline(always)]
fn section_step<const C: usize>(s: &Section, z: &mut [[f64; C]; 2], row: &mut [f64; C]) {
    let [b0, b1, b2] = s.b;
    let [_, a1, a2] = s.a;
    let [z0, z1] = z;
    for c in 0..C {
        let x_cur = row[c];
        let x_new = b0 * x_cur + z0[c];
        z0[c] = b1 * x_cur - a1 * x_new + z1[c];
        z1[c] = b2 * x_cur - a2 * x_new;
        row[c] = x_new;
    }
}

impl Sos {
    /// [`Sos::filter_causal`] of each of the `C` interleaved columns of `rows`, in place.
    pub fn filter_causal_rows<const C: usize>(&self, rows: &mut [[f64; C]]) {
        let Some(&first) = rows.first() else {
            return;
        };
        RowStates::steady(self, &first).run(rows.iter_mut());
    }

    /// [`Sos::filtfilt`] of each of the `C` interleaved columns of `rows`, in place and
    /// without copies: `rows` holds [`Sos::padlen`] rows of room, then the `n` signal rows,
    /// then another [`Sos::padlen`] rows of room; the room is overwritten by the odd
    /// extensions and the signal rows by the filtered signal, bit for bit what
    /// [`Sos::filtfilt`] returns for each column. Fails when `n` is not longer than the
    /// pad length.
    pub fn filtfilt_rows<const C: usize>(&self, rows: &mut [[f64; C]]) -> Result<(), FilterError> {
        let edge = self.padlen();
        let n = rows.len().saturating_sub(2 * edge);
        if n <= edge {
            return Err(FilterError::SignalTooShort {
                len: n,
                padlen: edge,
                min_len: edge + 1,
            });
        }
        // Odd extension: 2·x[0] − x[edge..1] before, 2·x[n−1] − x[n−2..n−2−edge] after.
        let (first, last) = (rows[edge], rows[edge + n - 1]);
        for i in 1..=edge {
            let inner = rows[edge + i];
            rows[edge - i] = std::array::from_fn(|c| 2.0 * first[c] - inner[c]);
            let inner = rows[edge + n - 1 - i];
            rows[edge + n - 1 + i] = std::array::from_fn(|c| 2.0 * last[c] - inner[c]);
        }
        RowStates::steady(self, &rows[0]).run(rows.iter_mut());
        RowStates::steady(self, &rows[rows.len() - 1]).run(rows.iter_mut().rev());
        Ok(())
    }
}

/// The memory of a running cascade: `[z0, z1]` per section, in section order.
#[derive(Debug, Clone, PartialEq)]
pub struct SosState {
    z: Vec<f64>,
}

impl SosState {
    /// The steady state for a constant input `x0` (`sosfilt_zi(sos)·x0`).
    pub fn steady(sos: &Sos, x0: f64) -> SosState {
        let z = sos
            .steady_state()
            .iter()
            .flat_map(|zi| [zi[0] * x0, zi[1] * x0])
            .collect();
        SosState { z }
    }

    /// The output for input `x` without changing the state (what [`SosState::step`] returns).
    pub fn output(&self, sos: &Sos, x: f64) -> f64 {
        let mut x_cur = x;
        for (s, z) in sos.sections.iter().zip(self.z.chunks_exact(2)) {
            x_cur = s.b[0] * x_cur + z[0];
        }
        x_cur
    }

    /// Filters one sample and updates the state (transposed direct form II, scipy's `sosfilt`
    /// arithmetic). Allocates nothing. The state must belong to `sos` (same section count);
    /// sections without a state are skipped.
    pub fn step(&mut self, sos: &Sos, x: f64) -> f64 {
        let mut x_cur = x;
        for (s, z) in sos.sections.iter().zip(self.z.chunks_exact_mut(2)) {
            let x_new = s.b[0] * x_cur + z[0];
            z[0] = s.b[1] * x_cur - s.a[1] * x_new + z[1];
            z[1] = s.b[2] * x_cur - s.a[2] * x_new;
            x_cur = x_new;
        }
        x_cur
    }

    /// Number of sections this state is for.
    pub fn section_count(&self) -> usize {
        self.z.len() / 2
    }

    /// The state as a flat slice `[z0, z1]` per section (for saving the FMU state).
    pub fn as_slice(&self) -> &[f64] {
        &self.z
    }

    /// A state restored from [`SosState::as_slice`]: a non-empty, even number of finite values.
    pub fn from_slice(values: &[f64]) -> Result<SosState, FilterError> {
        if values.is_empty() || !values.len().is_multiple_of(2) {
            return Err(FilterError::InvalidState {
                reason: format!(
                    "expected a non-empty even number of values (2 per section), got {}",
                    values.len()
                ),
            });
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(FilterError::InvalidState {
                reason: format!("value {i} must be finite, got {}", values[i]),
            });
        }
        Ok(SosState { z: values.to_vec() })
    }

    /// Whether this state fits `sos` (one pair of values per section).
    pub fn fits(&self, sos: &Sos) -> bool {
        self.section_count() == sos.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_order_matches_hand_bilinear_design() {
        // Order 1, f_c = 1 Hz at 100 Hz: W = 0.02, ω_a = 4·tan(0.01π);
        // H(s) = ω_a/(s + ω_a), s = 2(1 − z⁻¹)/(1 + z⁻¹)·2 ⇒ pole (4 − ω_a)/(4 + ω_a),
        // b0 = b1 = ω_a/(4 + ω_a).
        let wa = 4.0 * (0.01 * std::f64::consts::PI).tan();
        let sos = butter_lowpass(1, 1.0, 100.0).unwrap();
        assert_eq!(sos.len(), 1);
        let s = sos.sections()[0];
        let b0 = wa / (4.0 + wa);
        let a1 = -(4.0 - wa) / (4.0 + wa);
        assert!((s.b[0] - b0).abs() < 1e-15 && (s.b[1] - b0).abs() < 1e-15);
        assert_eq!(s.b[2], 0.0);
        assert!((s.a[1] - a1).abs() < 1e-15);
        assert_eq!(s.a[2], 0.0);
        assert_eq!(sos.padlen(), 6);
    }

    #[test]
    fn dc_gain_is_one_and_constant_input_stays_constant() {
        for order in 1..=6 {
            let sos = butter_lowpass(order, 2.5, 100.0).unwrap();
            let gain: f64 = sos.sections().iter().map(Section::dc_gain).product();
            assert!((gain - 1.0).abs() < 1e-12, "order {order}: {gain}");
            let y = sos.filter_causal(&[7.5; 50]);
            assert!(y.iter().all(|v| (v - 7.5).abs() < 1e-9), "order {order}");
            let y = sos.filtfilt(&[7.5; 50]).unwrap();
            assert!(y.iter().all(|v| (v - 7.5).abs() < 1e-9), "order {order}");
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        assert_eq!(
            butter_lowpass(0, 1.0, 100.0),
            Err(FilterError::InvalidOrder { order: 0 })
        );
        let e = butter_lowpass(2, 50.0, 100.0).unwrap_err();
        assert!(e.to_string().contains("filter.cutoffFrequency"), "{e}");
        assert!(e.to_string().contains("50 Hz"), "{e}");
        assert!(butter_lowpass(2, 0.0, 100.0).is_err());
        assert!(butter_lowpass(2, f64::NAN, 100.0).is_err());
        assert!(butter_lowpass(2, 1.0, f64::INFINITY).is_err());
        assert!(butter_lowpass(2, 1.0, -100.0).is_err());
        // ω_a^N overflows: 4·tan(0.49π)^400 > f64::MAX.
        assert!(matches!(
            butter_lowpass(400, 49.0, 100.0),
            Err(FilterError::DesignOverflow { order: 400, .. })
        ));
    }

    #[test]
    fn filtfilt_refuses_short_signal() {
        let sos = butter_lowpass(2, 1.0, 100.0).unwrap();
        assert_eq!(sos.padlen(), 9);
        let e = sos.filtfilt(&[0.0; 9]).unwrap_err();
        assert_eq!(
            e,
            FilterError::SignalTooShort {
                len: 9,
                padlen: 9,
                min_len: 10
            }
        );
        assert!(sos.filtfilt(&[0.0; 10]).is_ok());
    }

    #[test]
    fn output_peeks_what_step_returns_and_state_round_trips() {
        let sos = butter_lowpass(3, 5.0, 100.0).unwrap();
        let mut state = SosState::steady(&sos, 1.0);
        for k in 0..20 {
            let x = (k as f64 * 0.3).sin();
            let peek = state.output(&sos, x);
            assert_eq!(peek, state.step(&sos, x));
        }
        let restored = SosState::from_slice(state.as_slice()).unwrap();
        assert_eq!(restored, state);
        assert!(restored.fits(&sos));
        assert!(SosState::from_slice(&[1.0, 2.0, 3.0]).is_err());
        assert!(SosState::from_slice(&[1.0, f64::NAN]).is_err());
    }

    /// `|H(e^{jω})|` of the cascade at frequency `f_hz`.
    fn magnitude(sos: &Sos, f_hz: f64, fs_hz: f64) -> f64 {
        let w = 2.0 * std::f64::consts::PI * f_hz / fs_hz;
        let z1 = C64::new(w.cos(), -w.sin()); // z⁻¹
        let z2 = z1 * z1;
        sos.sections()
            .iter()
            .map(|s| {
                let num = C64::new(s.b[0], 0.0) + z1 * s.b[1] + z2 * s.b[2];
                let den = C64::new(s.a[0], 0.0) + z1 * s.a[1] + z2 * s.a[2];
                (num / den).norm()
            })
            .product()
    }

    proptest::proptest! {
        /// The defining properties of a digital Butterworth low-pass designed by the bilinear
        /// transform with pre-warping, for any order and cutoff: unit gain at 0 Hz, −3 dB
        /// (1/√2) exactly at the cutoff, and a zero at the Nyquist frequency.
        #[test]
        fn butterworth_magnitude_at_dc_cutoff_and_nyquist(
            order in 1usize..=10,
            cutoff_fraction in 0.002f64..0.98,
            fs_hz in 10.0f64..2000.0,
        ) {
            let fc = cutoff_fraction * fs_hz / 2.0;
            let sos = butter_lowpass(order, fc, fs_hz).unwrap();
            proptest::prop_assert_eq!(sos.len(), order.div_ceil(2));
            let dc = magnitude(&sos, 0.0, fs_hz);
            let at_cutoff = magnitude(&sos, fc, fs_hz);
            let nyquist = magnitude(&sos, fs_hz / 2.0, fs_hz);
            proptest::prop_assert!((dc - 1.0).abs() < 1e-9, "dc {}", dc);
            proptest::prop_assert!((at_cutoff - 0.5f64.sqrt()).abs() < 1e-9, "cutoff {}", at_cutoff);
            proptest::prop_assert!(nyquist < 1e-6, "nyquist {}", nyquist);
        }

        /// The interleaved, in-place row filters equal the column-wise ones bit for bit, for
        /// cascades of one to five sections (the fixed-size paths and the general one).
        #[test]
        fn row_filters_equal_the_column_filters_bit_for_bit(
            order in 1usize..=10,
            n in 1usize..80,
            columns in proptest::collection::vec(-100.0f64..100.0, 3 * 80),
        ) {
            let sos = butter_lowpass(order, 7.0, 100.0).unwrap();
            let column = |c: usize| -> Vec<f64> { (0..n).map(|k| columns[3 * k + c]).collect() };
            let edge = sos.padlen();
            let mut rows = vec![[0.0; 3]; n + 2 * edge];
            for (k, row) in rows[edge..edge + n].iter_mut().enumerate() {
                *row = [columns[3 * k], columns[3 * k + 1], columns[3 * k + 2]];
            }
            let mut causal: Vec<[f64; 3]> = rows[edge..edge + n].to_vec();
            sos.filter_causal_rows(&mut causal);
            let zero_phase = sos.filtfilt_rows(&mut rows);
            for c in 0..3 {
                let x = column(c);
                let expected = sos.filter_causal(&x);
                let got: Vec<f64> = causal.iter().map(|r| r[c]).collect();
                proptest::prop_assert_eq!(
                    got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                    expected.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                );
                match sos.filtfilt(&x) {
                    Ok(expected) => {
                        proptest::prop_assert!(zero_phase.is_ok());
                        let got: Vec<f64> = rows[edge..edge + n].iter().map(|r| r[c]).collect();
                        proptest::prop_assert_eq!(
                            got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                            expected.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
                        );
                    }
                    Err(e) => proptest::prop_assert_eq!(zero_phase.clone(), Err(e)),
                }
            }
        }

        /// Causal filtering is linear: filter(α·x + β·y) = α·filter(x) + β·filter(y).
        #[test]
        fn causal_filter_is_linear(
            order in 1usize..=6,
            alpha in -10.0f64..10.0,
            beta in -10.0f64..10.0,
            x in proptest::collection::vec(-100.0f64..100.0, 30),
            y in proptest::collection::vec(-100.0f64..100.0, 30),
        ) {
            let sos = butter_lowpass(order, 7.0, 100.0).unwrap();
            let mixed: Vec<f64> = x.iter().zip(&y).map(|(a, b)| alpha * a + beta * b).collect();
            let fx = sos.filter_causal(&x);
            let fy = sos.filter_causal(&y);
            let fm = sos.filter_causal(&mixed);
            // Inputs are at most 100 in size: allow 1e-9 of the largest possible mixed input.
            let scale = 1.0 + 100.0 * (alpha.abs() + beta.abs());
            for i in 0..30 {
                let expected = alpha * fx[i] + beta * fy[i];
                proptest::prop_assert!((fm[i] - expected).abs() < 1e-9 * scale);
            }
        }
    }
}
