//! The Butterworth low-pass of the causal chain for any sequence of sample steps.
//!
//! The filter is the analog Butterworth prototype of order `N` (unit cutoff), discretized
//! for each sample with the bilinear transform (the trapezoidal rule) pre-warped at the
//! cutoff `f_c`, for the actual step `h_k = t_k − t_{k−1}` of that sample. Its memory is the
//! prototype's continuous state, which does not depend on the step, so a change of step
//! carries it over unchanged.
//!
//! **Prototype.** The poles `−exp(±jφ_m)`, `φ_m = πm/(2N)`, `m = N−1, N−3, … > 0`, give one
//! section `y'' + 2ζ_m·y' + y = u` (`ζ_m = cos φ_m`) per conjugate pair, and an odd order one
//! more section `y' + y = u`; the derivatives are with respect to the prototype's normalized
//! time `τ`. Every section has unit gain at 0 Hz. The sections are cascaded, the most damped
//! first (the first-order one, then `ζ` decreasing), each one's output the next one's input.
//!
//! **State.** Per section the deviation from the steady state of its current input `u`:
//! `e = (y − u, dy/dτ)` (the second component 0 for the first-order section). With the
//! cascade's last input `u_k`, the `e` of every section is the whole memory
//! ([`StepFilterState`]): `1 + 2·⌈N/2⌉` numbers. The steady state of a constant input is
//! `e = 0` for every section, whatever the step.
//!
//! **Step.** Pre-warping maps the step to the prototype's time as `Δτ = 2·T`,
//! `T = tan(θ)`, `θ = π·f_c·h`. The trapezoidal rule `x_{k+1} = x_k + T·(ẋ_k + ẋ_{k+1})` on
//! `ẋ = A·x + B·u` (`x = (y, dy/dτ)`), written for `e_k = x_k + A⁻¹B·u_k`, is
//!
//! ```text
//! (I − T·A)·e_{k+1} = (I + T·A)·e_k + A⁻¹B·(u_{k+1} − u_k),        y_{k+1} = u_{k+1} + e_{k+1,0}
//! ```
//!
//! which for a second-order section (`A = [[0, 1], [−1, −2ζ]]`, `A⁻¹B = (−1, 0)`) is, with
//! `d = 1 + 2ζT + T²`,
//!
//! ```text
//! e_{k+1} = F·e_k + G·Δu,   F = [[1 + 2ζT − T², 2T], [−2T, 1 − 2ζT − T²]] / d,
//!                           G = (−(1 + 2ζT), T) / d
//! ```
//!
//! and for the first-order section `F = (1 − T)/(1 + T)`, `G = −1/(1 + T)`. For a constant
//! step `h` this is, as a transfer function, exactly `scipy.signal.butter(N, f_c,
//! fs=1/h, output='sos')` (the bilinear transform at `f_s = 1/h` pre-warped at `f_c`), so the
//! output equals `sosfilt` from `sosfilt_zi·x_0` to rounding (~10⁻¹² of the signal). A
//! constant input gives `Δu = 0`, so every `e` stays exactly 0 and the output equals the
//! input bit for bit over any sequence of steps. The rate component of `e` is in the
//! prototype's time `τ = ω_a·t` with the pre-warped `ω_a = 2·tan(θ)/h`, which is `2π·f_c`
//! only as `h → 0` (it exceeds it by `tan θ/θ − 1`, 3·10⁻⁴ at 1 Hz and 100 Hz): like the
//! pre-warping itself, a change of step warps the filter's time scale by that much.
//!
//! **Cutoff against the Nyquist frequency.** `T = tan(θ)` grows without bound as the cutoff
//! approaches the step's Nyquist frequency `1/(2h)` (`θ → π/2`) and has no meaning beyond
//! it. The angle is therefore clamped: `θ = min(π·f_c·h, θ_max)`, `θ_max =
//! (π/2)·`[`PREWARP_LIMIT_OF_NYQUIST`]. A step whose Nyquist frequency is below
//! `f_c / PREWARP_LIMIT_OF_NYQUIST` (including any step longer than that, however long) is
//! filtered as a step of `PREWARP_LIMIT_OF_NYQUIST / (2·f_c)`: the trapezoidal rule is
//! stable for every `T > 0`, so the output stays bounded and a constant input still gives
//! exactly itself, but the filter then lags real time. [`prewarp_clamped`] tells whether a
//! step is clamped (the FMU logs it).
//!
//! The discretization of a step ([`StepSections`]) is computed once and reused while the
//! step stays; running a sample allocates nothing.

use crate::signal::filter::FilterError;

/// The pre-warping angle `π·f_c·h` is clamped to this fraction of `π/2` (the angle at which
/// the cutoff reaches the step's Nyquist frequency).
pub const PREWARP_LIMIT_OF_NYQUIST: f64 = 0.9;

/// Whether a step of `step_s` is filtered as a shorter one: the cutoff `cutoff_hz` lies
/// above [`PREWARP_LIMIT_OF_NYQUIST`] of the step's Nyquist frequency `1/(2·step_s)` (or
/// either is not a number).
pub fn prewarp_clamped(cutoff_hz: f64, step_s: f64) -> bool {
    let fraction_of_nyquist = cutoff_hz * step_s * 2.0;
    fraction_of_nyquist.is_nan() || fraction_of_nyquist > PREWARP_LIMIT_OF_NYQUIST
}

/// The damping ratios `ζ` of the prototype's sections, most damped first (`1.0` marks the
/// first-order section of an odd order).
fn damping_ratios(order: usize) -> impl Iterator<Item = (f64, bool)> {
    let n = order as f64;
    let first_order = (order % 2 == 1).then_some((1.0, true));
    // m = 1 or 2 (odd or even order), then up by 2 to N−1: φ = πm/(2N) increasing, ζ falling.
    let start = if order % 2 == 1 { 2 } else { 1 };
    let pairs = (start..order).step_by(2).map(move |m| {
        let phi = std::f64::consts::PI * m as f64 / (2.0 * n);
        (phi.cos(), false)
    });
    first_order.into_iter().chain(pairs)
}

/// One section discretized for a step: `e ← F·e + G·Δu`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Discrete {
    f: [[f64; 2]; 2],
    g: [f64; 2],
}

impl Discrete {
    /// The section of damping `zeta` (first order if `first_order`) for `T = tan θ`.
    fn new(zeta: f64, first_order: bool, t: f64) -> Self {
        if first_order {
            let d = 1.0 + t;
            return Self {
                f: [[(1.0 - t) / d, 0.0], [0.0, 0.0]],
                g: [-1.0 / d, 0.0],
            };
        }
        let two_zeta_t = 2.0 * zeta * t;
        let t2 = t * t;
        let d = 1.0 + two_zeta_t + t2;
        Self {
            f: [
                [(1.0 + two_zeta_t - t2) / d, 2.0 * t / d],
                [-2.0 * t / d, (1.0 - two_zeta_t - t2) / d],
            ],
            g: [-(1.0 + two_zeta_t) / d, t / d],
        }
    }
}

/// The filter's sections discretized for one step (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct StepSections {
    order: usize,
    cutoff_hz: f64,
    step_s: f64,
    sections: Vec<Discrete>,
}

impl StepSections {
    /// The Butterworth low-pass of `order` and `cutoff_hz` discretized for `step_s`.
    pub fn new(order: usize, cutoff_hz: f64, step_s: f64) -> Result<Self, FilterError> {
        if order == 0 {
            return Err(FilterError::InvalidOrder { order });
        }
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0) {
            return Err(FilterError::InvalidCutoff {
                cutoff_hz,
                nyquist_hz: f64::INFINITY,
            });
        }
        let mut out = Self {
            order,
            cutoff_hz,
            step_s: f64::NAN,
            sections: Vec::with_capacity(order.div_ceil(2)),
        };
        out.set_step(step_s)?;
        Ok(out)
    }

    /// Discretizes the same filter for another step, reusing the memory.
    pub fn set_step(&mut self, step_s: f64) -> Result<(), FilterError> {
        if !(step_s.is_finite() && step_s > 0.0) {
            return Err(FilterError::InvalidSampleRate {
                sample_rate_hz: 1.0 / step_s,
            });
        }
        let limit = 0.5 * std::f64::consts::PI * PREWARP_LIMIT_OF_NYQUIST;
        let theta = (std::f64::consts::PI * self.cutoff_hz * step_s).min(limit);
        let t = theta.tan();
        self.sections.clear();
        self.sections
            .extend(damping_ratios(self.order).map(|(zeta, first)| Discrete::new(zeta, first, t)));
        self.step_s = step_s;
        Ok(())
    }

    /// The step \[s\] the sections are discretized for.
    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    /// Number of sections, `⌈order/2⌉`.
    pub fn len(&self) -> usize {
        self.sections.len()
    }

    /// Always false: a filter has at least one section.
    pub fn is_empty(&self) -> bool {
        self.sections.is_empty()
    }
}

/// The memory of a running filter: the last input and `e` of every section (see the module
/// documentation). Independent of the step.
#[derive(Debug, Clone, PartialEq)]
pub struct StepFilterState {
    /// `[u_k, e_0, e_1 of section 0, e_0, e_1 of section 1, …]`.
    values: Vec<f64>,
}

impl StepFilterState {
    /// The steady state of the constant input `x0` for a filter of `sections` sections.
    pub fn steady(sections: usize, x0: f64) -> Self {
        let mut values = vec![0.0; 1 + 2 * sections];
        values[0] = x0;
        Self { values }
    }

    /// The output for the next input `x` after a step discretized by `sos`, without changing
    /// the state (what [`StepFilterState::step`] returns).
    pub fn output(&self, sos: &StepSections, x: f64) -> f64 {
        let mut previous = self.values[0];
        let mut current = x;
        for (s, e) in sos.sections.iter().zip(self.values[1..].chunks_exact(2)) {
            let du = current - previous;
            let e0 = s.f[0][0] * e[0] + s.f[0][1] * e[1] + s.g[0] * du;
            previous += e[0];
            current += e0;
        }
        current
    }

    /// Filters the next input `x` after a step discretized by `sos` and updates the state.
    /// Allocates nothing. The state must have as many sections as `sos`.
    pub fn step(&mut self, sos: &StepSections, x: f64) -> f64 {
        let (input, rest) = self.values.split_at_mut(1);
        let mut previous = input[0];
        let mut current = x;
        input[0] = x;
        for (s, e) in sos.sections.iter().zip(rest.chunks_exact_mut(2)) {
            let du = current - previous;
            let e0 = s.f[0][0] * e[0] + s.f[0][1] * e[1] + s.g[0] * du;
            let e1 = s.f[1][0] * e[0] + s.f[1][1] * e[1] + s.g[1] * du;
            previous += e[0];
            current += e0;
            e[0] = e0;
            e[1] = e1;
        }
        current
    }

    /// Number of sections this state is for.
    pub fn section_count(&self) -> usize {
        (self.values.len() - 1) / 2
    }

    /// Whether this state fits `sos`.
    pub fn fits(&self, sos: &StepSections) -> bool {
        self.section_count() == sos.len()
    }

    /// The state as a flat slice `[u, e_0, e_1, …]` (for saving the FMU state).
    pub fn as_slice(&self) -> &[f64] {
        &self.values
    }

    /// A state restored from [`StepFilterState::as_slice`]: `1 + 2·sections` finite values,
    /// at least one section.
    pub fn from_slice(values: &[f64]) -> Result<Self, FilterError> {
        if values.len() < 3 || values.len().is_multiple_of(2) {
            return Err(FilterError::InvalidState {
                reason: format!(
                    "expected 1 + 2 values per section (an odd number ≥ 3), got {}",
                    values.len()
                ),
            });
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(FilterError::InvalidState {
                reason: format!("value {i} must be finite, got {}", values[i]),
            });
        }
        Ok(Self {
            values: values.to_vec(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::signal::filter::butter_lowpass;

    /// Runs the filter over `x` with the steps `steps` (`x.len() − 1` of them).
    fn run(order: usize, fc: f64, x: &[f64], steps: &[f64]) -> Vec<f64> {
        let mut sos = StepSections::new(order, fc, steps[0]).unwrap();
        let mut state = StepFilterState::steady(sos.len(), x[0]);
        let mut y = vec![x[0]];
        for (&h, &v) in steps.iter().zip(&x[1..]) {
            if h != sos.step_s() {
                sos.set_step(h).unwrap();
            }
            let peek = state.output(&sos, v);
            let out = state.step(&sos, v);
            assert_eq!(peek.to_bits(), out.to_bits());
            y.push(out);
        }
        y
    }

    #[test]
    fn first_order_is_the_hand_bilinear_design() {
        // Order 1, 1 Hz at 100 Hz: T = tan(0.01π), pole (1 − T)/(1 + T); from rest at 0, a
        // unit input gives y_1 = 1 + G·1 = T/(1 + T) = b0 (the bilinear b0 = b1 = T/(1 + T)).
        let t = (0.01 * std::f64::consts::PI).tan();
        let sos = StepSections::new(1, 1.0, 0.01).unwrap();
        let mut state = StepFilterState::steady(1, 0.0);
        let y1 = state.step(&sos, 1.0);
        assert!((y1 - t / (1.0 + t)).abs() < 1e-15, "{y1}");
        let y2 = state.step(&sos, 1.0);
        // y_2 = b0 + b1 − a1·y_1 with a1 = −(1 − T)/(1 + T).
        let expected = 2.0 * t / (1.0 + t) + (1.0 - t) / (1.0 + t) * y1;
        assert!((y2 - expected).abs() < 1e-15, "{y2} vs {expected}");
    }

    #[test]
    fn constant_step_equals_the_sos_cascade() {
        let x: Vec<f64> = (0..400)
            .map(|k| 10.0 + (0.07 * k as f64).sin() * 5.0 + if k > 150 { 3.0 } else { 0.0 })
            .collect();
        for order in 1..=7 {
            for (fs, fc) in [(100.0, 1.0), (100.0, 20.0), (1000.0, 2.0)] {
                let sos = butter_lowpass(order, fc, fs).unwrap();
                let reference = sos.filter_causal(&x);
                let got = run(order, fc, &x, &vec![1.0 / fs; x.len() - 1]);
                for (k, (g, r)) in got.iter().zip(&reference).enumerate() {
                    assert!((g - r).abs() < 1e-10, "order {order} {fs} {fc} sample {k}");
                }
            }
        }
    }

    #[test]
    fn beyond_nyquist_the_step_is_clamped_and_stays_bounded() {
        assert!(!prewarp_clamped(1.0, 0.01));
        assert!(!prewarp_clamped(1.0, 0.45));
        assert!(prewarp_clamped(1.0, 0.4500001));
        assert!(prewarp_clamped(1.0, 1e9));
        let long = StepSections::new(4, 1.0, 1e6).unwrap();
        let limit = StepSections::new(4, 1.0, 0.45).unwrap();
        for (a, b) in long.sections.iter().zip(&limit.sections) {
            for (x, y) in
                a.f.iter()
                    .flatten()
                    .chain(&a.g)
                    .zip(b.f.iter().flatten().chain(&b.g))
            {
                assert!((x - y).abs() < 1e-12, "{x} vs {y}");
            }
        }
        let mut state = StepFilterState::steady(long.len(), 0.0);
        for k in 0..200 {
            let y = state.step(&long, if k % 2 == 0 { 1.0 } else { -1.0 });
            assert!(y.abs() <= 2.0, "{k}: {y}");
        }
    }

    #[test]
    fn bad_designs_and_states_are_refused() {
        assert!(StepSections::new(0, 1.0, 0.01).is_err());
        assert!(StepSections::new(2, 0.0, 0.01).is_err());
        assert!(StepSections::new(2, 1.0, 0.0).is_err());
        assert!(StepSections::new(2, 1.0, f64::NAN).is_err());
        assert!(StepFilterState::from_slice(&[1.0, 2.0]).is_err());
        assert!(StepFilterState::from_slice(&[1.0, 2.0, f64::INFINITY]).is_err());
        let s = StepFilterState::from_slice(&[1.0, 2.0, 3.0, 4.0, 5.0]).unwrap();
        assert_eq!(s.section_count(), 2);
        assert_eq!(s.as_slice(), &[1.0, 2.0, 3.0, 4.0, 5.0]);
    }

    proptest::proptest! {
        /// A constant input gives exactly itself over any sequence of steps, from 1 µs to
        /// steps far beyond the Nyquist limit.
        #[test]
        fn constant_input_is_kept_bit_for_bit(
            order in 1usize..=8,
            fc in 0.1f64..50.0,
            x0 in -1e4f64..1e4,
            log_steps in proptest::collection::vec(-6.0f64..2.0, 1..60),
        ) {
            let steps: Vec<f64> = log_steps.iter().map(|e| 10f64.powf(*e)).collect();
            let y = run(order, fc, &vec![x0; steps.len() + 1], &steps);
            for v in y {
                proptest::prop_assert_eq!(v.to_bits(), x0.to_bits());
            }
        }

        /// The state carries over a change of step: once the filter follows a ramp of
        /// 0.5 per second at 10 ms steps, one step `h` of 1 µs … 20 ms moves the output by
        /// the ramp's `0.5·h` to 1 %.
        #[test]
        fn the_state_carries_over_a_change_of_step(
            log_step in -6.0f64..-1.7,
        ) {
            let h = 10f64.powf(log_step);
            let mut sos = StepSections::new(2, 1.0, 0.01).unwrap();
            let mut state = StepFilterState::steady(sos.len(), 100.0);
            let mut y = 0.0;
            for k in 1..=300 {
                y = state.step(&sos, 100.0 + 0.5 * k as f64 * 0.01);
            }
            let u_last = 100.0 + 0.5 * 3.0;
            sos.set_step(h).unwrap();
            let next = state.step(&sos, u_last + 0.5 * h);
            // The filtered ramp moves at ≤ 0.5 per second.
            let moved = next - y;
            proptest::prop_assert!((moved - 0.5 * h).abs() <= 0.005 * h + 1e-12, "{} -> {}", y, next);
        }
    }
}
