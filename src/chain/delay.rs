//! The reference delay line (`referenceDelay`): the filtered reference as it was `D`
//! seconds ago.
//!
//! Semantics for the value at time `t_k` with delay `D ≥ 0`, over the committed samples
//! `(t_i, y_i)`, `i < k`, and the current sample `(t_k, y_k)`:
//!
//! * `D = 0`: `y_k`;
//! * the target `t_k − D` between two samples: linear interpolation between them (so the
//!   delay need not be a multiple of the step, and variable steps are handled);
//! * the target before the first sample: the first sample's value is held (the signal is
//!   taken as constant before it started, as the filters are).
//!
//! Samples that no future query can need are dropped on [`DelayLine::push`], so the buffer
//! holds about `D / h + 2` samples; its capacity is reused, so steady operation allocates
//! nothing.

use std::collections::VecDeque;

/// A time-stamped buffer of past values.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DelayLine {
    entries: VecDeque<(f64, f64)>,
}

impl DelayLine {
    /// An empty line.
    pub fn new() -> Self {
        Self::default()
    }

    /// The value at `time_s − delay_s`, given the current (not yet pushed) sample.
    pub fn value_at(&self, delay_s: f64, time_s: f64, value: f64) -> f64 {
        let target = time_s - delay_s;
        if delay_s <= 0.0 || target >= time_s {
            return value;
        }
        let Some(&(t_first, y_first)) = self.entries.front() else {
            return value;
        };
        if target <= t_first {
            return y_first;
        }
        // First committed entry strictly after the target; the one before it is ≤ target.
        let after = self.entries.partition_point(|&(t, _)| t <= target);
        let Some(&(t0, y0)) = self.entries.get(after.saturating_sub(1)) else {
            return value;
        };
        let (t1, y1) = self.entries.get(after).copied().unwrap_or((time_s, value));
        if t1 <= t0 {
            return y1;
        }
        y0 + (target - t0) / (t1 - t0) * (y1 - y0)
    }

    /// Commits a sample; times must increase. Drops what no later query needs.
    pub fn push(&mut self, delay_s: f64, time_s: f64, value: f64) {
        if delay_s <= 0.0 {
            self.entries.clear();
            return;
        }
        self.entries.push_back((time_s, value));
        let oldest_target = time_s - delay_s;
        while self.entries.len() >= 2 && self.entries[1].0 <= oldest_target {
            self.entries.pop_front();
        }
    }

    /// The buffered samples `(time, value)`, oldest first.
    pub fn entries(&self) -> impl ExactSizeIterator<Item = (f64, f64)> + '_ {
        self.entries.iter().copied()
    }

    /// A line restored from [`DelayLine::entries`]; `None` unless the times are finite and
    /// strictly increasing.
    pub fn from_entries(entries: impl IntoIterator<Item = (f64, f64)>) -> Option<Self> {
        let entries: VecDeque<(f64, f64)> = entries.into_iter().collect();
        let ordered = entries.iter().all(|(t, _)| t.is_finite())
            && entries
                .iter()
                .zip(entries.iter().skip(1))
                .all(|(a, b)| a.0 < b.0);
        ordered.then_some(Self { entries })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_holds_first_value() {
        let d = 0.025;
        let mut line = DelayLine::new();
        // Samples every 0.01 s of y = 100·t + 5.
        let y = |t: f64| 100.0 * t + 5.0;
        // t = 0: target −0.025 before the first sample → the current (first) value.
        assert_eq!(line.value_at(d, 0.0, y(0.0)), 5.0);
        line.push(d, 0.0, y(0.0));
        // t = 0.01: target −0.015 → held first value 5.
        assert_eq!(line.value_at(d, 0.01, y(0.01)), 5.0);
        line.push(d, 0.01, y(0.01));
        line.push(d, 0.02, y(0.02));
        line.push(d, 0.03, y(0.03));
        // t = 0.04: target 0.015, between 0.01 (6) and 0.02 (7): 6.5.
        assert!((line.value_at(d, 0.04, y(0.04)) - 6.5).abs() < 1e-12);
        line.push(d, 0.04, y(0.04));
        // Pruning kept the sample at or before the oldest target 0.015 (t = 0.01).
        assert_eq!(line.entries().next().map(|e| e.0), Some(0.01));
        // A delay shorter than the step interpolates with the current sample:
        // t = 0.05, D = 0.004: target 0.046 between 0.04 (9) and 0.05 (10): 9.6.
        assert!((line.value_at(0.004, 0.05, y(0.05)) - 9.6).abs() < 1e-12);
        assert_eq!(line.value_at(0.0, 0.05, 42.0), 42.0);
    }
}
