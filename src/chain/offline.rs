//! The chain over a whole recorded signal.
//!
//! 1. Non-finite real inputs are replaced by the last finite value (`inputValid` false; such a
//!    sample is never evaluated, `evaluationValid` false).
//! 2. Stage 0 conditions the wheel torques into `τ_w` per sample.
//! 3. Stage 1 filters `τ_w`, the three speeds and the reference with a Butterworth low-pass
//!    designed for the mean sample rate `(n − 1)/(t_last − t_0)` (the filters assume uniform
//!    sampling, as logs at a fixed rate have; the differences use the actual times):
//!    [`FilterMode::ZeroPhase`] = `scipy.signal.sosfiltfilt` (the offline method),
//!    [`FilterMode::Causal`] = `sosfilt` from the steady state of the first sample.
//! 4. Stage 2: accelerations of the filtered speeds, central differences with
//!    `numpy.gradient(y, t)` semantics (zero-phase) or backward differences
//!    `α_k = (ω_k − ω_{k−1})/h_k`, `α_0 = 0` (causal).
//! 5. Stages 3–10 per sample ([`super::compute_stages`]), then the comparison and the gate.
//!
//! [`run_offline_with`] takes the samples from a function of the index and hands each
//! sample's outputs to a sink as they are computed, so a caller keeps only what it needs;
//! beyond its inputs it holds one row of the five filtered signals per sample (40 B).
//! [`run_offline`] collects every output of a slice of samples.
//!
//! The reference is compared without delay in zero-phase mode (offline the delay is
//! estimated instead); in causal mode `referenceDelay` is applied as online, so that for
//! uniformly sampled signals the causal mode equals [`super::run_causal`] (to rounding: the
//! online form designs its filter for the first step, this one for the mean step).

use super::{
    ChainError, ChainOutputs, DelayLine, FILTERED, INITIAL_HELD, LookupHints, OIL_TEMPERATURE,
    RawSample, StageInputs, Tables, compare, compute_stages_from, filter_inputs, gate, hold_inputs,
    inputs_finite,
};
use crate::params::ChainParameters;
use crate::signal::filter::butter_lowpass;

/// How [`run_offline`] filters and differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilterMode {
    /// Zero-phase filtering (`sosfiltfilt`) and central differences: the offline DVM.
    ZeroPhase,
    /// Causal filtering (`sosfilt`) and backward differences: what the FMU computes.
    Causal,
}

/// Why [`run_offline_with`] stopped: the chain could not run, or the sink refused a sample.
#[derive(Debug)]
pub enum OfflineError<E> {
    /// The chain cannot run on these samples (nothing was passed to the sink).
    Chain(ChainError),
    /// The sink's error for the sample it refused.
    Sink(E),
}

impl<E> From<ChainError> for OfflineError<E> {
    fn from(e: ChainError) -> Self {
        Self::Chain(e)
    }
}

/// Runs the chain over `samples` (times finite and strictly increasing) and returns every
/// sample's outputs.
pub fn run_offline(
    params: &ChainParameters,
    tables: &Tables,
    samples: &[RawSample],
    mode: FilterMode,
) -> Result<Vec<ChainOutputs>, ChainError> {
    let mut out = Vec::with_capacity(samples.len());
    let result = run(
        params,
        tables,
        samples.len(),
        |k| samples[k],
        mode,
        |_, o| {
            out.push(o);
            Ok::<(), std::convert::Infallible>(())
        },
    );
    match result {
        Ok(()) => Ok(out),
        Err(OfflineError::Chain(e)) => Err(e),
        Err(OfflineError::Sink(never)) => match never {},
    }
}

/// Runs the chain over the `n` samples `sample(0) … sample(n − 1)` (times finite and
/// strictly increasing) and calls `sink(k, outputs)` for each sample in order; the outputs
/// equal [`run_offline`]'s bit for bit. A sink error stops the run.
///
/// `sample` must give the same sample for the same index every time: it is called up to
/// three times per index (the times are checked first, then the signals are filtered, then
/// the stages run), so the samples need not be held in memory as [`RawSample`]s.
pub fn run_offline_with<E>(
    params: &ChainParameters,
    tables: &Tables,
    n: usize,
    sample: impl Fn(usize) -> RawSample,
    mode: FilterMode,
    mut sink: impl FnMut(usize, &ChainOutputs) -> Result<(), E>,
) -> Result<(), OfflineError<E>> {
    run(params, tables, n, sample, mode, |k, o| sink(k, &o))
}

/// [`run_offline_with`] with the outputs handed over by value (a collecting sink moves them
/// into place): checks the parameters and the times, filters the inputs, then runs the
/// differences and stages 3–11 sample by sample.
#[inline(always)]
fn run<E>(
    params: &ChainParameters,
    tables: &Tables,
    n: usize,
    sample: impl Fn(usize) -> RawSample,
    mode: FilterMode,
    mut sink: impl FnMut(usize, ChainOutputs) -> Result<(), E>,
) -> Result<(), OfflineError<E>> {
    params.validate().map_err(ChainError::from)?;
    if n == 0 {
        return Err(ChainError::EmptySignal.into());
    }
    let times = check_times(n, &sample)?;
    let (rows, edge) = filter_rows(params, n, &sample, mode, &times)?;
    let filtered = &rows[edge..edge + n];
    let differences = Differences {
        filtered,
        mode,
        uniform: times.uniform,
        first_step_s: times.first_step_s,
    };

    // Past the filter only the oil temperature of the held inputs is used (the gate and the
    // loss maps); whether every input was finite is the only other thing to know.
    let mut held_oil_temperature_k = INITIAL_HELD[OIL_TEMPERATURE];
    let mut hints = LookupHints::default();
    let mut delay = DelayLine::new();
    let mut last_gear_change = f64::NEG_INFINITY;
    let mut previous_gear = 0;
    let mut t_prev = f64::NAN;
    let mut next = sample(0);
    for (k, row) in filtered.iter().enumerate() {
        let mut s = next;
        if k + 1 < n {
            next = sample(k + 1);
        }
        let input_valid = inputs_finite(&s);
        if s.oil_temperature_k.is_finite() {
            held_oil_temperature_k = s.oil_temperature_k;
        } else {
            s.oil_temperature_k = held_oil_temperature_k;
        }
        let t = s.time_s;
        let accel = differences.at(k, t_prev, t, next.time_s);
        let inputs = StageInputs {
            time_s: t,
            wheel_torque_nm: row[0],
            engine_speed_rad_s: row[1],
            turbine_speed_rad_s: row[2],
            output_speed_rad_s: row[3],
            engine_acceleration_rad_s2: accel[0],
            turbine_acceleration_rad_s2: accel[1],
            output_acceleration_rad_s2: accel[2],
            gear: s.gear,
            oil_temperature_k: s.oil_temperature_k,
            lockup_closed: s.lockup_closed,
        };
        let stages = compute_stages_from(params, tables, &inputs, &mut hints);
        let reference = match mode {
            FilterMode::ZeroPhase => row[4],
            FilterMode::Causal => {
                let r = delay.value_at(params.reference_delay_s, t, row[4]);
                delay.push(params.reference_delay_s, t, row[4]);
                r
            }
        };
        if k > 0 && s.gear != previous_gear {
            last_gear_change = t;
        }
        previous_gear = s.gear;
        let (deviation_nm, relative_deviation, within_tolerance) =
            compare(params, stages.crankshaft_torque_nm, reference);
        let outputs = ChainOutputs {
            inputs,
            stages,
            reference_filtered_nm: reference,
            deviation_nm,
            relative_deviation,
            within_tolerance,
            evaluation_valid: gate(params, &s, t - last_gear_change, input_valid),
            input_valid,
        };
        sink(k, outputs).map_err(OfflineError::Sink)?;
        t_prev = t;
    }
    Ok(())
}

/// The time axis of the samples, as [`check_times`] found it.
struct TimeSteps {
    first_s: f64,
    last_s: f64,
    /// The step between the first two samples (NaN for a single sample).
    first_step_s: f64,
    /// Whether every step equals the first (for `numpy.gradient`'s uniform formula).
    uniform: bool,
}

/// Checks that the `n` sample times are finite and strictly increasing (the first offender
/// is the error) and whether their steps are uniform.
#[inline(always)]
fn check_times(n: usize, sample: &impl Fn(usize) -> RawSample) -> Result<TimeSteps, ChainError> {
    let mut previous = f64::NAN;
    let mut first_step = f64::NAN;
    let mut uniform = true;
    for i in 0..n {
        let t = sample(i).time_s;
        if !t.is_finite() {
            return Err(ChainError::TimeNotFinite {
                index: i as u64,
                time_s: t,
            });
        }
        if i > 0 {
            if t <= previous {
                return Err(ChainError::TimeNotAdvancing {
                    index: i as u64,
                    time_s: t,
                    previous_s: previous,
                });
            }
            let d = t - previous;
            if i == 1 {
                first_step = d;
            } else if d != first_step {
                uniform = false;
            }
        }
        previous = t;
    }
    Ok(TimeSteps {
        first_s: sample(0).time_s,
        last_s: previous,
        first_step_s: first_step,
        uniform,
    })
}

/// Stages 0 and 1: the held, conditioned filter inputs, one row per sample, filtered in
/// place, with `edge` rows of room on each side (returned with the rows): zero-phase
/// filtering needs room for the odd extensions at both ends. The extensions' room is written
/// by the filter; the signal rows are pushed (no zero fill of the whole buffer).
#[inline(always)]
fn filter_rows(
    params: &ChainParameters,
    n: usize,
    sample: &impl Fn(usize) -> RawSample,
    mode: FilterMode,
    times: &TimeSteps,
) -> Result<(Vec<[f64; FILTERED]>, usize), ChainError> {
    let sos = if n == 1 {
        None
    } else {
        let step = (times.last_s - times.first_s) / (n - 1) as f64;
        params.validate_step(step)?;
        Some(butter_lowpass(
            params.filter.order,
            params.filter.cutoff_hz,
            1.0 / step,
        )?)
    };
    let edge = match (&sos, mode) {
        (Some(sos), FilterMode::ZeroPhase) => sos.padlen(),
        _ => 0,
    };
    let mut rows = Vec::with_capacity(n + 2 * edge);
    rows.resize(edge, [0.0; FILTERED]);
    let mut held = INITIAL_HELD;
    rows.extend((0..n).map(|k| {
        let mut x = sample(k);
        hold_inputs(&mut x, &mut held);
        filter_inputs(&params.wheel, &x)
    }));
    rows.resize(n + 2 * edge, [0.0; FILTERED]);
    if let Some(sos) = &sos {
        match mode {
            FilterMode::ZeroPhase => sos.filtfilt_rows(&mut rows)?,
            FilterMode::Causal => sos.filter_causal_rows(&mut rows),
        }
    }
    Ok((rows, edge))
}

/// Stage 2: the accelerations of the three filtered speeds. Zero-phase, as
/// `numpy.gradient(y, t)`: uniform steps `(y[k+1] − y[k−1])/(2h)`, otherwise the
/// three-point formula; one-sided differences at the ends. Causal: backward differences.
struct Differences<'a> {
    filtered: &'a [[f64; FILTERED]],
    mode: FilterMode,
    uniform: bool,
    first_step_s: f64,
}

impl Differences<'_> {
    /// The accelerations at sample `k` (time `t`, between `t_prev` and `t_next`).
    #[inline(always)]
    fn at(&self, k: usize, t_prev: f64, t: f64, t_next: f64) -> [f64; 3] {
        let n = self.filtered.len();
        let y = |j: usize, c: usize| self.filtered[j][c + 1];
        let (uniform, first_step) = (self.uniform, self.first_step_s);
        match self.mode {
            FilterMode::ZeroPhase if n < 2 => [0.0; 3],
            FilterMode::ZeroPhase if k == 0 => {
                let h = t_next - t;
                std::array::from_fn(|c| (y(1, c) - y(0, c)) / h)
            }
            FilterMode::ZeroPhase if k == n - 1 => {
                let h = if uniform { first_step } else { t - t_prev };
                std::array::from_fn(|c| (y(k, c) - y(k - 1, c)) / h)
            }
            FilterMode::ZeroPhase if uniform => {
                std::array::from_fn(|c| (y(k + 1, c) - y(k - 1, c)) / (2.0 * first_step))
            }
            FilterMode::ZeroPhase => {
                let dx1 = t - t_prev;
                let dx2 = t_next - t;
                let a = -dx2 / (dx1 * (dx1 + dx2));
                let b = (dx2 - dx1) / (dx1 * dx2);
                let c3 = dx1 / (dx2 * (dx1 + dx2));
                std::array::from_fn(|c| a * y(k - 1, c) + b * y(k, c) + c3 * y(k + 1, c))
            }
            FilterMode::Causal if k == 0 => [0.0; 3],
            FilterMode::Causal => std::array::from_fn(|c| (y(k, c) - y(k - 1, c)) / (t - t_prev)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chain::compute_stages;
    use crate::params::LossIteration;
    use crate::signal::derivative::gradient;
    use crate::stages::conditioning;
    use crate::table::{Axis, Curve, LossMap};
    use proptest::prelude::*;

    /// The chain over a whole signal as separate passes over whole columns: held copies of
    /// the samples, one vector per signal, `Sos::filtfilt` / `Sos::filter_causal` and
    /// `gradient` per column, then `compute_stages` (no hints) per sample. The reference
    /// [`run_offline_with`] must equal bit for bit.
    fn reference(
        params: &ChainParameters,
        tables: &Tables,
        samples: &[RawSample],
        mode: FilterMode,
    ) -> Result<Vec<ChainOutputs>, ChainError> {
        params.validate()?;
        let n = samples.len();
        if n == 0 {
            return Err(ChainError::EmptySignal);
        }
        for (i, s) in samples.iter().enumerate() {
            if !s.time_s.is_finite() {
                return Err(ChainError::TimeNotFinite {
                    index: i as u64,
                    time_s: s.time_s,
                });
            }
            if i > 0 && s.time_s <= samples[i - 1].time_s {
                return Err(ChainError::TimeNotAdvancing {
                    index: i as u64,
                    time_s: s.time_s,
                    previous_s: samples[i - 1].time_s,
                });
            }
        }
        let mut held = INITIAL_HELD;
        let mut valid = Vec::new();
        let clean: Vec<RawSample> = samples
            .iter()
            .map(|s| {
                let mut x = *s;
                valid.push(hold_inputs(&mut x, &mut held));
                x
            })
            .collect();
        let time: Vec<f64> = clean.iter().map(|s| s.time_s).collect();
        let columns: [Vec<f64>; 5] = [
            clean
                .iter()
                .map(|s| {
                    conditioning::wheel_sum(
                        &params.wheel,
                        s.wheel_torque_left_nm,
                        s.wheel_torque_right_nm,
                    )
                })
                .collect(),
            clean.iter().map(|s| s.engine_speed_rad_s).collect(),
            clean.iter().map(|s| s.turbine_speed_rad_s).collect(),
            clean.iter().map(|s| s.gearbox_output_speed_rad_s).collect(),
            clean.iter().map(|s| s.reference_torque_nm).collect(),
        ];
        let filtered: [Vec<f64>; 5] = if n == 1 {
            columns.clone()
        } else {
            let step = (time[n - 1] - time[0]) / (n - 1) as f64;
            params.validate_step(step)?;
            let sos = butter_lowpass(params.filter.order, params.filter.cutoff_hz, 1.0 / step)?;
            let mut out: [Vec<f64>; 5] = Default::default();
            for (o, c) in out.iter_mut().zip(&columns) {
                *o = match mode {
                    FilterMode::ZeroPhase => sos.filtfilt(c)?,
                    FilterMode::Causal => sos.filter_causal(c),
                };
            }
            out
        };
        let derivative = |y: &[f64]| -> Vec<f64> {
            match mode {
                FilterMode::ZeroPhase if n >= 2 => gradient(y, &time),
                FilterMode::ZeroPhase => vec![0.0; n],
                FilterMode::Causal => (0..n)
                    .map(|k| {
                        if k == 0 {
                            0.0
                        } else {
                            (y[k] - y[k - 1]) / (time[k] - time[k - 1])
                        }
                    })
                    .collect(),
            }
        };
        let accel = [
            derivative(&filtered[1]),
            derivative(&filtered[2]),
            derivative(&filtered[3]),
        ];
        let mut delay = DelayLine::new();
        let mut last_gear_change = f64::NEG_INFINITY;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let s = &clean[k];
            let inputs = StageInputs {
                time_s: s.time_s,
                wheel_torque_nm: filtered[0][k],
                engine_speed_rad_s: filtered[1][k],
                turbine_speed_rad_s: filtered[2][k],
                output_speed_rad_s: filtered[3][k],
                engine_acceleration_rad_s2: accel[0][k],
                turbine_acceleration_rad_s2: accel[1][k],
                output_acceleration_rad_s2: accel[2][k],
                gear: s.gear,
                oil_temperature_k: s.oil_temperature_k,
                lockup_closed: s.lockup_closed,
            };
            let stages = compute_stages(params, tables, &inputs);
            let reference = match mode {
                FilterMode::ZeroPhase => filtered[4][k],
                FilterMode::Causal => {
                    let r = delay.value_at(params.reference_delay_s, s.time_s, filtered[4][k]);
                    delay.push(params.reference_delay_s, s.time_s, filtered[4][k]);
                    r
                }
            };
            if k > 0 && s.gear != clean[k - 1].gear {
                last_gear_change = s.time_s;
            }
            let (deviation_nm, relative_deviation, within_tolerance) =
                compare(params, stages.crankshaft_torque_nm, reference);
            out.push(ChainOutputs {
                inputs,
                stages,
                reference_filtered_nm: reference,
                deviation_nm,
                relative_deviation,
                within_tolerance,
                evaluation_valid: gate(params, s, s.time_s - last_gear_change, valid[k]),
                input_valid: valid[k],
            });
        }
        Ok(out)
    }

    /// Loss maps nonlinear in every coordinate over several cells, so that the inversions
    /// iterate, change cells and clamp.
    fn tables() -> Tables {
        let ax = |p: Vec<f64>| Axis::new(p).unwrap();
        let loss = |scale: f64| {
            LossMap::from_fn(
                &[1, 2, 3, 4, 5, 6],
                ax(vec![300.0, 330.0, 360.0]),
                ax(vec![0.0, 150.0, 300.0, 450.0, 700.0]),
                ax(vec![-400.0, -150.0, -50.0, 0.0, 60.0, 200.0, 450.0]),
                move |g, th, w, t| {
                    scale
                        * (2.0
                            + 0.1 * g as f64
                            + 0.02 * (360.0 - th)
                            + 0.01 * w
                            + 0.03 * t.abs()
                            + 2e-5 * t * t)
                },
            )
            .unwrap()
        };
        Tables {
            gearbox_loss: loss(1.0),
            oil_pump_loss: loss(0.5),
            converter: Curve::new(vec![0.0, 0.4, 0.8, 1.0], vec![0.45, 0.55, 0.8, 1.0]).unwrap(),
            residual: Curve::new(vec![80.0, 200.0, 400.0, 600.0], vec![-4.0, 1.0, 3.0, -2.0])
                .unwrap(),
        }
    }

    /// Bitwise equality of two results: `Debug` writes every `f64` with the shortest digits
    /// that read back to it (and `-0` as `-0.0`), so equal texts mean equal values.
    fn same<T: std::fmt::Debug>(a: &T, b: &T) -> bool {
        format!("{a:?}") == format!("{b:?}")
    }

    fn signal() -> impl Strategy<Value = (Vec<RawSample>, bool)> {
        (
            1usize..70,
            prop::bool::ANY,
            prop::collection::vec((-1.0f64..1.0, 0u8..10, 0u8..20), 70),
            -300.0f64..500.0,
            50.0f64..400.0,
        )
            .prop_map(|(n, uniform, noise, level, speed)| {
                let mut t = 0.0;
                let samples = (0..n)
                    .map(|k| {
                        let (r, gear_pick, nan_pick) = noise[k];
                        t += if uniform {
                            0.01
                        } else {
                            0.01 * (1.0 + 0.3 * r)
                        };
                        let phase = k as f64 * 0.3;
                        let nan = |v: f64, which: u8| if nan_pick == which { f64::NAN } else { v };
                        RawSample {
                            time_s: t,
                            wheel_torque_left_nm: nan(level * (1.0 + 0.5 * phase.sin()) + r, 1),
                            wheel_torque_right_nm: nan(-level * (1.0 + 0.4 * phase.cos()), 2),
                            engine_speed_rad_s: nan(speed + 40.0 * phase.sin() + r, 3),
                            turbine_speed_rad_s: nan(0.9 * speed + 30.0 * phase.cos(), 4),
                            gearbox_output_speed_rad_s: nan(0.4 * speed + 10.0 * r, 5),
                            gear: if gear_pick == 0 {
                                0
                            } else {
                                3 + i32::from(gear_pick % 3)
                            },
                            oil_temperature_k: nan(310.0 + 60.0 * (0.05 * k as f64).sin(), 6),
                            lockup_closed: gear_pick % 2 == 0,
                            reference_torque_nm: nan(0.3 * level + 20.0 * r, 7),
                        }
                    })
                    .collect();
                (samples, uniform)
            })
    }

    proptest! {
        /// The fused, in-place run with lookup hints gives the column-wise passes' outputs
        /// and errors bit for bit, zero-phase and causal, on uniform and non-uniform times,
        /// with non-finite inputs, gear changes and signals too short to filter.
        #[test]
        fn equals_the_column_wise_passes_bit_for_bit(
            (samples, _uniform) in signal(),
            iterations in 0u32..6,
            zero_phase in prop::bool::ANY,
        ) {
            let params = ChainParameters {
                loss_iteration: LossIteration { max_iterations: iterations.max(1), tolerance_nm: 0.05 },
                reference_delay_s: 0.03,
                ..ChainParameters::default()
            };
            let mode = if zero_phase { FilterMode::ZeroPhase } else { FilterMode::Causal };
            let t = tables();
            let expected = reference(&params, &t, &samples, mode);
            let got = run_offline(&params, &t, &samples, mode);
            prop_assert!(same(&got, &expected), "{:?}\n{:?}", got, expected);
        }
    }

    #[test]
    fn sink_error_stops_the_run() {
        let samples: Vec<RawSample> = (0..50)
            .map(|k| RawSample {
                time_s: 0.01 * k as f64,
                wheel_torque_left_nm: 300.0,
                wheel_torque_right_nm: -300.0,
                engine_speed_rad_s: 250.0,
                turbine_speed_rad_s: 240.0,
                gearbox_output_speed_rad_s: 100.0,
                gear: 3,
                oil_temperature_k: 350.0,
                lockup_closed: true,
                reference_torque_nm: 150.0,
            })
            .collect();
        let mut seen = Vec::new();
        let r = run_offline_with(
            &ChainParameters::default(),
            &tables(),
            samples.len(),
            |k| samples[k],
            FilterMode::ZeroPhase,
            |k, _| {
                seen.push(k);
                if k == 3 { Err("full") } else { Ok(()) }
            },
        );
        assert!(matches!(r, Err(OfflineError::Sink("full"))), "{r:?}");
        assert_eq!(seen, vec![0, 1, 2, 3]);
        // A chain error reaches no sink.
        let r = run_offline_with(
            &ChainParameters::default(),
            &tables(),
            0,
            |k| samples[k],
            FilterMode::ZeroPhase,
            |_, _| Err("called"),
        );
        assert!(
            matches!(r, Err(OfflineError::Chain(ChainError::EmptySignal))),
            "{r:?}"
        );
    }
}
