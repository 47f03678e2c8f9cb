//! The chain over a whole recorded signal.
//!
//! 1. Non-finite real inputs are replaced by the last finite value (`inputValid` false).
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
//! The reference is compared without delay in zero-phase mode (offline the delay is
//! estimated instead); in causal mode `referenceDelay` is applied as online, so that for
//! uniformly sampled signals the causal mode equals [`super::run_causal`] (to rounding: the
//! online form designs its filter for the first step, this one for the mean step).

use super::{
    ChainError, ChainOutputs, DelayLine, INITIAL_HELD, RawSample, StageInputs, Tables, compare,
    compute_stages, gate, hold_inputs,
};
use crate::params::ChainParameters;
use crate::signal::derivative::gradient;
use crate::signal::filter::butter_lowpass;
use crate::stages::conditioning;

/// How [`run_offline`] filters and differentiates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FilterMode {
    /// Zero-phase filtering (`sosfiltfilt`) and central differences: the offline DVM.
    ZeroPhase,
    /// Causal filtering (`sosfilt`) and backward differences: what the FMU computes.
    Causal,
}

/// Runs the chain over `samples` (times finite and strictly increasing).
pub fn run_offline(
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
    let mut valid = Vec::with_capacity(n);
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
            evaluation_valid: gate(params, s, s.time_s - last_gear_change),
            input_valid: valid[k],
        });
    }
    Ok(out)
}
