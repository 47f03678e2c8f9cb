//! The health of a log's channels: invalid samples, dead channels, long dropouts.
//!
//! A sample of a channel is **invalid** when it is not finite (NaN, ±∞, an empty cell): the
//! chain holds the last finite value for it and reports `inputValid` false, and such a sample
//! is never evaluated. `verify` and `spectrum` use this one definition ([`is_invalid`]).
//!
//! Over a whole log, a channel is
//! - **dead** when every sample is invalid, or when every sample has the same value (a sensor
//!   that does not move over a whole log measures nothing; not so for the oil temperature,
//!   which may stay within its resolution over a short log);
//! - cut by a **long dropout** when more than [`LONG_DROPOUT_S`] lie between the first invalid
//!   sample of a run and the next valid one (or the last sample).
//!
//! `verify` reports both (warning lines and `report.md`). A log whose wheel torque channel is
//! dead — all invalid, or constant while the reference torque changes — cannot be verified:
//! its verdict is *not evaluable*, never an ECM fault. The chain's other real inputs, all
//! invalid, leave no sample evaluable either.

use super::vehicle::{Input, Vehicle};

/// A run of invalid samples longer than this is reported as a dropout \[s\].
pub const LONG_DROPOUT_S: f64 = 1.0;

/// The real chain inputs whose invalid samples make `inputValid` false, in [`Input::ALL`]
/// order.
pub const CHAIN_REAL_INPUTS: [Input; 7] = [
    Input::WheelTorqueLeft,
    Input::WheelTorqueRight,
    Input::EngineSpeed,
    Input::TurbineSpeed,
    Input::GearboxOutputSpeed,
    Input::OilTemperature,
    Input::ReferenceTorque,
];

/// Whether a sample is invalid (not finite): what the chain holds and never evaluates.
pub fn is_invalid(value: f64) -> bool {
    !value.is_finite()
}

/// A run of invalid samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dropout {
    /// First invalid sample.
    pub start_index: usize,
    /// Number of invalid samples.
    pub samples: usize,
    /// Time of the first invalid sample \[s\].
    pub start_s: f64,
    /// From the first invalid sample to the next valid one (or the last sample) \[s\].
    pub duration_s: f64,
}

/// What is wrong with a whole channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dead {
    /// Every sample is invalid.
    AllInvalid,
    /// Every sample has this value.
    Constant(f64),
}

/// The health of one channel over a log.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelHealth {
    /// Number of invalid samples.
    pub invalid: usize,
    /// Whether the channel is dead.
    pub dead: Option<Dead>,
    /// The runs of invalid samples longer than [`LONG_DROPOUT_S`].
    pub long_dropouts: Vec<Dropout>,
}

/// The health of `values` sampled at `time_s` (same length, at least one sample); with
/// `constant_is_dead` false a constant channel is not dead (the oil temperature may stay
/// within its resolution over a short log).
pub fn channel_health(time_s: &[f64], values: &[f64], constant_is_dead: bool) -> ChannelHealth {
    let n = values.len().min(time_s.len());
    let mut invalid = 0;
    let mut long_dropouts = Vec::new();
    let mut run_start: Option<usize> = None;
    for k in 0..=n {
        let bad = k < n && is_invalid(values[k]);
        invalid += usize::from(bad);
        match (bad, run_start) {
            (true, None) => run_start = Some(k),
            (false, Some(s)) => {
                let end_s = time_s[k.min(n - 1)];
                let duration_s = end_s - time_s[s];
                if duration_s > LONG_DROPOUT_S {
                    long_dropouts.push(Dropout {
                        start_index: s,
                        samples: k - s,
                        start_s: time_s[s],
                        duration_s,
                    });
                }
                run_start = None;
            }
            _ => {}
        }
    }
    let dead = if n > 0 && invalid == n {
        Some(Dead::AllInvalid)
    } else if n > 1
        && invalid == 0
        && values[..n].iter().all(|&v| v == values[0])
        && constant_is_dead
    {
        Some(Dead::Constant(values[0]))
    } else {
        None
    };
    ChannelHealth {
        invalid,
        dead,
        long_dropouts,
    }
}

/// The health of the chain's real inputs of a log, and whether the log can be verified.
#[derive(Debug, Clone, PartialEq)]
pub struct LogHealth {
    /// One entry per [`CHAIN_REAL_INPUTS`] input.
    pub channels: Vec<(Input, ChannelHealth)>,
    /// Samples with at least one invalid chain input (`inputValid` false).
    pub invalid_samples: usize,
    /// Why the log cannot be verified (`None`: it can).
    pub not_evaluable: Option<String>,
}

impl LogHealth {
    /// The health of every chain real input of a log (`column(input)` its samples, SI).
    pub fn of<'a>(time_s: &[f64], column: impl Fn(Input) -> &'a [f64], vehicle: &Vehicle) -> Self {
        let channels: Vec<(Input, ChannelHealth)> = CHAIN_REAL_INPUTS
            .iter()
            .map(|&input| {
                let constant_is_dead = input != Input::OilTemperature;
                (
                    input,
                    channel_health(time_s, column(input), constant_is_dead),
                )
            })
            .collect();
        // The reference changes when its valid samples take at least two values.
        let mut reference = column(Input::ReferenceTorque)
            .iter()
            .copied()
            .filter(|v| !is_invalid(*v));
        let first = reference.next();
        let reference_moves = first.is_some_and(|r0| reference.any(|v| v != r0));
        let mut reasons = Vec::new();
        for (input, h) in &channels {
            let wheel = matches!(input, Input::WheelTorqueLeft | Input::WheelTorqueRight);
            let dead = match h.dead {
                Some(Dead::AllInvalid) => true,
                Some(Dead::Constant(_)) => wheel && reference_moves,
                None => false,
            };
            if dead {
                reasons.push(format!(
                    "{} (column `{}`) is dead: {}",
                    input.name(),
                    vehicle.signal(*input).column,
                    describe_dead(h)
                ));
            }
        }
        let not_evaluable = (!reasons.is_empty()).then(|| reasons.join("; "));
        let invalid_samples = (0..time_s.len())
            .filter(|&k| {
                CHAIN_REAL_INPUTS
                    .iter()
                    .any(|&input| column(input).get(k).is_some_and(|&v| is_invalid(v)))
            })
            .count();
        Self {
            channels,
            invalid_samples,
            not_evaluable,
        }
    }

    /// `wheelTorqueLeft 120, referenceTorque 3` for the channels with invalid samples (empty
    /// when there are none).
    pub fn invalid_counts(&self) -> String {
        self.channels
            .iter()
            .filter(|(_, h)| h.invalid > 0)
            .map(|(input, h)| format!("{} {}", input.name(), h.invalid))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// One warning line per dead channel and per long dropout, naming the channel and its
    /// column, the time and the length.
    pub fn warnings(&self, vehicle: &Vehicle) -> Vec<String> {
        let mut out = Vec::new();
        for (input, h) in &self.channels {
            let name = format!(
                "{} (column `{}`)",
                input.name(),
                vehicle.signal(*input).column
            );
            if h.dead.is_some() {
                out.push(format!("{name} is dead: {}", describe_dead(h)));
            }
            for d in &h.long_dropouts {
                out.push(format!(
                    "{name}: dropout of {:.2} s from {:.2} s ({} invalid samples), longer than \
                     {LONG_DROPOUT_S} s; those samples are not evaluated",
                    d.duration_s, d.start_s, d.samples
                ));
            }
        }
        out
    }
}

/// `every sample is invalid (not finite)` or `constant at 0 over the whole log`.
fn describe_dead(h: &ChannelHealth) -> String {
    match h.dead {
        Some(Dead::AllInvalid) => format!("all {} samples are invalid (not finite)", h.invalid),
        Some(Dead::Constant(v)) => format!(
            "constant at {} over the whole log",
            crankcheck::params::format_number(v)
        ),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(n: usize) -> Vec<f64> {
        (0..n).map(|k| 0.01 * k as f64).collect()
    }

    #[test]
    fn invalid_is_not_finite() {
        assert!(is_invalid(f64::NAN) && is_invalid(f64::INFINITY) && is_invalid(f64::NEG_INFINITY));
        assert!(!is_invalid(0.0) && !is_invalid(f64::MAX) && !is_invalid(-0.0));
    }

    #[test]
    fn dead_channels_and_long_dropouts() {
        let t = times(500);
        let h = channel_health(&t, &[f64::NAN; 500], true);
        assert_eq!(h.dead, Some(Dead::AllInvalid));
        assert_eq!(h.invalid, 500);
        // One run over the whole log: 0 to 4.99 s.
        assert_eq!(h.long_dropouts.len(), 1);
        assert!((h.long_dropouts[0].duration_s - 4.99).abs() < 1e-9);
        let h = channel_health(&t, &[12.5; 500], true);
        assert_eq!(h.dead, Some(Dead::Constant(12.5)));
        assert_eq!(channel_health(&t, &[12.5; 500], false).dead, None);
        // 1.00 … 2.00 s invalid (101 samples): 1.01 s to the next valid sample, reported;
        // 3.00 … 3.98 s (99 samples): 0.99 s to the next valid sample, not reported.
        let values: Vec<f64> = (0..500)
            .map(|k| match k {
                100..=200 => f64::NAN,
                300..=398 => f64::INFINITY,
                _ => k as f64,
            })
            .collect();
        let h = channel_health(&t, &values, true);
        assert_eq!(h.dead, None);
        assert_eq!(h.invalid, 200);
        assert_eq!(h.long_dropouts.len(), 1, "{:?}", h.long_dropouts);
        let d = h.long_dropouts[0];
        assert_eq!((d.start_index, d.samples), (100, 101));
        assert!((d.start_s - 1.0).abs() < 1e-12 && (d.duration_s - 1.01).abs() < 1e-9);
    }
}
