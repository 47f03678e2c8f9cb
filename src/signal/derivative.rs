//! Time derivatives of (filtered) speeds: `α = dω/dt` (stage 2).
//!
//! * Offline: [`gradient`], with `numpy.gradient(y, t)` semantics (default `edge_order=1`):
//!   interior points by second-order central differences, also for non-uniform spacing with
//!   `h₁ = t_i − t_{i−1}`, `h₂ = t_{i+1} − t_i`:
//!
//!   ```text
//!   y'_i = −h₂/(h₁(h₁+h₂))·y_{i−1} + (h₂−h₁)/(h₁h₂)·y_i + h₁/(h₂(h₁+h₂))·y_{i+1}
//!   ```
//!
//!   which for uniform spacing `h` (all differences of `t` exactly equal) is evaluated as
//!   numpy does, `(y_{i+1} − y_{i−1}) / (2h)`; the end points by first-order one-sided
//!   differences `(y_1 − y_0)/h_1` and `(y_{n−1} − y_{n−2})/h_{n−1}`.
//! * Online: [`BackwardDifference`], `α_k = (ω_k − ω_{k−1}) / h_k` with the step `h_k` the
//!   sample ran with (the causal chain's `t_k − t_{k−1}`, see [`crate::chain::CausalChain`])
//!   and `α_0 = 0`.
//!
//! Units follow the inputs: rad/s over s gives rad/s².

/// `numpy.gradient(y, t)`: the derivative of the samples `y` taken at the times `t`.
///
/// One sample gives `[0.0]` (numpy refuses fewer than two samples; a single sample has no
/// slope), no samples give an empty vector.
///
/// # Panics
/// If `y` and `t` differ in length (a programming error: the columns of one log).
pub fn gradient(y: &[f64], t: &[f64]) -> Vec<f64> {
    assert_eq!(
        y.len(),
        t.len(),
        "gradient: {} values but {} time stamps",
        y.len(),
        t.len()
    );
    let n = y.len();
    match n {
        0 => return Vec::new(),
        1 => return vec![0.0],
        _ => {}
    }
    let dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let uniform = dt.iter().all(|&d| d == dt[0]);
    let mut out = vec![0.0; n];
    if uniform {
        let h = dt[0];
        for i in 1..n - 1 {
            out[i] = (y[i + 1] - y[i - 1]) / (2.0 * h);
        }
        out[0] = (y[1] - y[0]) / h;
        out[n - 1] = (y[n - 1] - y[n - 2]) / h;
    } else {
        for i in 1..n - 1 {
            let dx1 = dt[i - 1];
            let dx2 = dt[i];
            let a = -dx2 / (dx1 * (dx1 + dx2));
            let b = (dx2 - dx1) / (dx1 * dx2);
            let c = dx1 / (dx2 * (dx1 + dx2));
            out[i] = a * y[i - 1] + b * y[i] + c * y[i + 1];
        }
        out[0] = (y[1] - y[0]) / dt[0];
        out[n - 1] = (y[n - 1] - y[n - 2]) / dt[n - 2];
    }
    out
}

/// Online backward difference `α_k = (ω_k − ω_{k−1}) / h_k` with the step `h_k` the sample
/// ran with, `α_0 = 0`.
///
/// [`BackwardDifference::rate`] gives the value for a new sample without committing it (the
/// FMU's `fmi2GetReal` before `fmi2DoStep`); [`BackwardDifference::update`] commits it.
/// After the first sample, a step that is not positive and finite gives the last rate again
/// and is not committed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BackwardDifference {
    previous: Option<f64>,
    last_rate: f64,
}

impl BackwardDifference {
    /// A difference with no memory: the next sample gives rate 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// The rate for `value` a step of `step_s` after the memory, without changing it.
    pub fn rate(&self, step_s: f64, value: f64) -> f64 {
        match self.previous {
            None => 0.0,
            Some(_) if !(step_s.is_finite() && step_s > 0.0) => self.last_rate,
            Some(v_prev) => (value - v_prev) / step_s,
        }
    }

    /// The rate for `value` a step of `step_s` after the memory; `value` then becomes the
    /// memory.
    pub fn update(&mut self, step_s: f64, value: f64) -> f64 {
        let rate = self.rate(step_s, value);
        if self.previous.is_none() || (step_s.is_finite() && step_s > 0.0) {
            self.previous = Some(value);
            self.last_rate = rate;
        }
        rate
    }

    /// The memory as `[has_previous (0 or 1), previous value, last rate]`.
    pub fn to_array(&self) -> [f64; 3] {
        match self.previous {
            None => [0.0, 0.0, self.last_rate],
            Some(v) => [1.0, v, self.last_rate],
        }
    }

    /// The memory restored from [`BackwardDifference::to_array`].
    pub fn from_array(values: [f64; 3]) -> Self {
        Self {
            previous: (values[0] != 0.0).then_some(values[1]),
            last_rate: values[2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_of_quadratic_is_exact_in_the_interior_non_uniform() {
        // y = t², y' = 2t; the three-point non-uniform formula is exact for quadratics.
        let t = [0.0, 0.1, 0.25, 0.3, 0.5];
        let y: Vec<f64> = t.iter().map(|v| v * v).collect();
        let g = gradient(&y, &t);
        for i in 1..4 {
            assert!((g[i] - 2.0 * t[i]).abs() < 1e-12, "{i}: {}", g[i]);
        }
        // Edges: one-sided, (0.01 − 0)/0.1 = 0.1 and (0.25 − 0.09)/0.2 = 0.8.
        assert!((g[0] - 0.1).abs() < 1e-12);
        assert!((g[4] - 0.8).abs() < 1e-12);
    }

    #[test]
    fn gradient_uniform_hand_values() {
        // y = [1, 4, 9, 16], h = 0.5: [(4−1)/0.5, (9−1)/1, (16−4)/1, (16−9)/0.5].
        let g = gradient(&[1.0, 4.0, 9.0, 16.0], &[0.0, 0.5, 1.0, 1.5]);
        assert_eq!(g, vec![6.0, 8.0, 12.0, 14.0]);
        assert_eq!(gradient(&[3.0], &[0.0]), vec![0.0]);
        assert!(gradient(&[], &[]).is_empty());
    }

    #[test]
    fn backward_difference_hand_values() {
        let mut d = BackwardDifference::new();
        assert_eq!(d.update(0.0, 10.0), 0.0);
        assert_eq!(d.rate(0.01, 10.5), 50.0);
        assert_eq!(d.update(0.01, 10.5), 50.0);
        // h = 0.02: (10.1 − 10.5)/0.02 = −20.
        assert!((d.update(0.02, 10.1) + 20.0).abs() < 1e-9);
        // A step that does not advance: last rate, memory unchanged.
        assert!((d.update(0.0, 99.0) + 20.0).abs() < 1e-9);
        assert!((d.update(f64::NAN, 99.0) + 20.0).abs() < 1e-9);
        let restored = BackwardDifference::from_array(d.to_array());
        assert_eq!(restored, d);
        // 1 µs: (10.1 + 1e-5 − 10.1)/1e-6 = 10.
        assert!((restored.rate(1e-6, 10.1 + 1e-5) - 10.0).abs() < 1e-6);
        assert_eq!(restored.rate(1e-6, 10.1), 0.0);
    }

    proptest::proptest! {
        /// For a line `y = a + b·t` every point of the gradient is `b`, whatever the spacing.
        #[test]
        fn gradient_of_a_line_is_its_slope(
            a in -1e3f64..1e3,
            b in -1e3f64..1e3,
            steps in proptest::collection::vec(0.001f64..0.1, 1..40),
        ) {
            let mut t = vec![0.0];
            for h in &steps {
                t.push(t[t.len() - 1] + h);
            }
            let y: Vec<f64> = t.iter().map(|t| a + b * t).collect();
            for (i, g) in gradient(&y, &t).iter().enumerate() {
                proptest::prop_assert!((g - b).abs() < 1e-7 * (1.0 + b.abs() + a.abs()), "{}: {}", i, g);
            }
        }
    }
}
