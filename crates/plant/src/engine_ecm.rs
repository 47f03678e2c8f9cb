//! Engine and ECM: the torque the engine produces (the truth) and the torque the ECM reports.
//!
//! # Engine (truth)
//!
//! `trueCrankshaftTorque` τ is the torque produced at the crankshaft with the engine's own
//! inertia excluded (the quantity the ECM claims to report). It follows a target with a
//! first-order lag of time constant `T` (`engine.timeConstant`):
//!
//! `dτ/dt = (τ* − τ)/T`, with `τ* = min(τ_req, τ_FL(ω_e))` when fired (`τ_req > 0`) and
//! `τ* = −D(ω_e)` in fuel cut (`τ_req ≤ 0`), `τ_FL` the full-load curve and `D` the fuel-cut
//! drag of [`crate::vehicle_data`].
//!
//! The inputs (torque request, engine speed) are held constant over a communication step, so
//! the target is constant over the step and the lag is integrated exactly:
//! `τ(t + h) = τ* + (τ(t) − τ*)·e^(−h/T)`. At initialization τ starts at its target (the engine
//! is already producing the requested torque).
//!
//! # ECM model (reference)
//!
//! The undelayed modeled torque at sample k is, when fired,
//! `r_k = τ_k·(1 + ecm.gainError) + ecm.offset + e_vvt`, `e_vvt = +ecm.vvtStep` below
//! `ecm.vvtSpeed` and `−ecm.vvtStep` at or above it; in fuel cut the ECM's drag model is
//! exact: `r_k = τ_k`. The mode and the engine speed used for sample k are the inputs held over
//! the step that ends at `t_k` (at `t_0`: the inputs set during initialization).
//!
//! # CAN delay: sample semantics
//!
//! `referenceTorque(t_k) = r̃(t_k − d)`, `d = ecm.canDelay`, where `r̃` is the piecewise-linear
//! interpolant through the samples `(t_j, r_j)` of the communication points `j ≤ k`, and
//! `r̃(t) = r_0` for `t ≤ t_0`. With a fixed step `h` and `d = m·h` this is exactly
//! `referenceTorque_k = r_{k−m}` (`r_0` for `k < m`): a pure delay of `m` samples. A query time
//! within 1e-9·max(1, |t|) s of a stored sample returns that sample exactly.
//!
//! No output depends directly on the inputs at the same instant (both are functions of the
//! state), so coupling `trueCrankshaftTorque → Driveline → engineSpeed → EngineEcm` has no
//! algebraic loop.

use crate::vehicle_data::{fuel_cut_drag_nm, full_load_torque_nm};
use crate::{PlantError, check};
use std::collections::VecDeque;

/// Parameters of the engine and the ECM model.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineEcmParams {
    /// `ecm.gainError` \[1\].
    pub gain_error: f64,
    /// `ecm.offset` [N·m].
    pub offset_nm: f64,
    /// `ecm.vvtStep` [N·m].
    pub vvt_step_nm: f64,
    /// `ecm.vvtSpeed` [rad/s].
    pub vvt_speed_rad_s: f64,
    /// `ecm.canDelay` \[s\].
    pub can_delay_s: f64,
    /// `engine.timeConstant` \[s\].
    pub time_constant_s: f64,
}

impl Default for EngineEcmParams {
    fn default() -> Self {
        Self {
            gain_error: 0.02,
            offset_nm: 0.0,
            vvt_step_nm: 3.0,
            vvt_speed_rad_s: crate::rpm_to_rad_s(3000.0),
            can_delay_s: 0.03,
            time_constant_s: 0.1,
        }
    }
}

impl EngineEcmParams {
    pub fn validate(&self) -> Result<(), PlantError> {
        check("ecm.gainError", self.gain_error, "> -1", |v| v > -1.0)?;
        check("ecm.offset", self.offset_nm, "a finite number", |_| true)?;
        check("ecm.vvtStep", self.vvt_step_nm, "a finite number", |_| true)?;
        check("ecm.vvtSpeed", self.vvt_speed_rad_s, ">= 0", |v| v >= 0.0)?;
        check("ecm.canDelay", self.can_delay_s, "0 <= d <= 10 s", |v| {
            (0.0..=10.0).contains(&v)
        })?;
        check("engine.timeConstant", self.time_constant_s, "> 0", |v| {
            v > 0.0
        })
    }
}

/// Inputs, held over a communication step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineEcmInputs {
    /// `torqueRequest` [N·m]; ≤ 0 means fuel cut.
    pub torque_request_nm: f64,
    /// `engineSpeed` [rad/s].
    pub engine_speed_rad_s: f64,
}

/// The time-varying part of an [`EngineEcm`].
#[derive(Debug, Clone, PartialEq)]
pub struct EngineEcmSnapshot {
    pub time_s: f64,
    pub torque_nm: f64,
    /// Delay-line samples `(t_j, r_j)`, oldest first.
    pub history: Vec<(f64, f64)>,
}

/// The engine + ECM model.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineEcm {
    params: EngineEcmParams,
    time_s: f64,
    torque_nm: f64,
    /// Samples `(t_j, r_j)` of the undelayed reference, oldest first; only those needed for
    /// `t − d` are kept.
    history: VecDeque<(f64, f64)>,
    decay: StepDecay,
}

/// The lag's factor `exp(−h/T)` for the step size `h` of the last step, so that a run of equal
/// steps evaluates the exponential once (the same number every time).
#[derive(Debug, Clone, Copy, Default)]
struct StepDecay {
    /// The bits of `h` and `exp(−h/T)`.
    last: Option<(u64, f64)>,
}

impl StepDecay {
    fn factor(&mut self, step_s: f64, time_constant_s: f64) -> f64 {
        match self.last {
            Some((bits, decay)) if bits == step_s.to_bits() => decay,
            _ => {
                let decay = (-step_s / time_constant_s).exp();
                self.last = Some((step_s.to_bits(), decay));
                decay
            }
        }
    }
}

/// A cache of a pure function of the step size and the (fixed) time constant: two models
/// equal in everything else behave alike whatever it holds.
impl PartialEq for StepDecay {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl EngineEcm {
    /// Starts at `start_time_s` with the engine at its target for `inputs`.
    pub fn new(
        params: EngineEcmParams,
        start_time_s: f64,
        inputs: EngineEcmInputs,
    ) -> Result<Self, PlantError> {
        params.validate()?;
        let torque_nm = target_torque_nm(inputs);
        let mut model = Self {
            params,
            time_s: start_time_s,
            torque_nm,
            history: VecDeque::with_capacity(64),
            decay: StepDecay::default(),
        };
        let r0 = model.undelayed_reference_nm(inputs);
        model.history.push_back((start_time_s, r0));
        Ok(model)
    }

    pub fn params(&self) -> &EngineEcmParams {
        &self.params
    }

    /// The current time \[s\].
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// `trueCrankshaftTorque` [N·m] at the current time.
    pub fn true_crankshaft_torque_nm(&self) -> f64 {
        self.torque_nm
    }

    /// The ECM model before the delay for the current truth and the given (held) inputs.
    fn undelayed_reference_nm(&self, inputs: EngineEcmInputs) -> f64 {
        if is_fuel_cut(inputs) {
            self.torque_nm
        } else {
            let p = &self.params;
            let vvt = if inputs.engine_speed_rad_s < p.vvt_speed_rad_s {
                p.vvt_step_nm
            } else {
                -p.vvt_step_nm
            };
            self.torque_nm * (1.0 + p.gain_error) + p.offset_nm + vvt
        }
    }

    /// `referenceTorque` [N·m] at the current time (after the CAN delay).
    pub fn reference_torque_nm(&self) -> f64 {
        let query = self.time_s - self.params.can_delay_s;
        let tol = 1e-9 * query.abs().max(1.0);
        let Some(&(t_first, r_first)) = self.history.front() else {
            return f64::NAN;
        };
        if query <= t_first + tol {
            return r_first;
        }
        let mut previous = (t_first, r_first);
        for &(t, r) in self.history.iter().skip(1) {
            if (query - t).abs() <= tol {
                return r;
            }
            if query < t {
                let (t0, r0) = previous;
                return r0 + (r - r0) * (query - t0) / (t - t0);
            }
            previous = (t, r);
        }
        previous.1
    }

    /// Everything that evolves in time, for saving and restoring (FMU states).
    pub fn snapshot(&self) -> EngineEcmSnapshot {
        EngineEcmSnapshot {
            time_s: self.time_s,
            torque_nm: self.torque_nm,
            history: self.history.iter().copied().collect(),
        }
    }

    /// A model with `params` in the state of `snapshot`.
    pub fn from_snapshot(
        params: EngineEcmParams,
        snapshot: &EngineEcmSnapshot,
    ) -> Result<Self, PlantError> {
        params.validate()?;
        if snapshot.history.is_empty() {
            return Err(PlantError::Parameter {
                name: "FMU state",
                expected: "a delay line with at least one sample",
                actual: "an empty one".into(),
            });
        }
        Ok(Self {
            params,
            time_s: snapshot.time_s,
            torque_nm: snapshot.torque_nm,
            history: snapshot.history.iter().copied().collect(),
            decay: StepDecay::default(),
        })
    }

    /// Advances by `step_s` with the inputs held; appends the new sample to the delay line.
    pub fn do_step(&mut self, inputs: EngineEcmInputs, step_s: f64) -> Result<(), PlantError> {
        check("communicationStepSize", step_s, "> 0", |v| v > 0.0)?;
        let target = target_torque_nm(inputs);
        let decay = self.decay.factor(step_s, self.params.time_constant_s);
        self.torque_nm = target + (self.torque_nm - target) * decay;
        self.time_s += step_s;
        let r = self.undelayed_reference_nm(inputs);
        self.history.push_back((self.time_s, r));
        // Drop samples that no later query (t − d only grows) can need: keep the newest sample
        // at or before t − d and everything after it.
        let query = self.time_s - self.params.can_delay_s;
        while self.history.len() >= 2 && self.history[1].0 <= query {
            self.history.pop_front();
        }
        Ok(())
    }
}

fn is_fuel_cut(inputs: EngineEcmInputs) -> bool {
    inputs.torque_request_nm <= 0.0
}

/// The lag's target `τ*` [N·m] for the inputs.
pub fn target_torque_nm(inputs: EngineEcmInputs) -> f64 {
    if is_fuel_cut(inputs) {
        -fuel_cut_drag_nm(inputs.engine_speed_rad_s)
    } else {
        inputs
            .torque_request_nm
            .min(full_load_torque_nm(inputs.engine_speed_rad_s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rpm_to_rad_s;

    fn fired(request: f64, rpm: f64) -> EngineEcmInputs {
        EngineEcmInputs {
            torque_request_nm: request,
            engine_speed_rad_s: rpm_to_rad_s(rpm),
        }
    }

    #[test]
    fn first_order_lag_reaches_63_percent_after_one_time_constant() {
        let params = EngineEcmParams {
            can_delay_s: 0.0,
            ..Default::default()
        };
        let mut e = EngineEcm::new(params, 0.0, fired(100.0, 2000.0)).unwrap();
        for _ in 0..10 {
            e.do_step(fired(200.0, 2000.0), 0.01).unwrap();
        }
        // 100 + 100·(1 − e^(−1)) = 163.212…
        let expected = 100.0 + 100.0 * (1.0 - (-1.0f64).exp());
        assert!((e.true_crankshaft_torque_nm() - expected).abs() < 1e-9);
    }

    #[test]
    fn full_load_and_fuel_cut_targets() {
        assert_eq!(target_torque_nm(fired(500.0, 3000.0)), 350.0);
        assert!((target_torque_nm(fired(300.0, 1200.0)) - 264.0).abs() < 1e-9);
        // Fuel cut at 3000 rpm: −(18 + 7.5 + 1.8).
        assert!((target_torque_nm(fired(0.0, 3000.0)) + 27.3).abs() < 1e-9);
    }

    #[test]
    fn reference_errors_when_fired_and_exact_in_fuel_cut() {
        let params = EngineEcmParams {
            gain_error: 0.05,
            offset_nm: 2.0,
            vvt_step_nm: 4.0,
            vvt_speed_rad_s: rpm_to_rad_s(3000.0),
            can_delay_s: 0.0,
            time_constant_s: 0.1,
        };
        let below = EngineEcm::new(params.clone(), 0.0, fired(200.0, 2000.0)).unwrap();
        assert!((below.reference_torque_nm() - (210.0 + 2.0 + 4.0)).abs() < 1e-9);
        let above = EngineEcm::new(params.clone(), 0.0, fired(200.0, 3500.0)).unwrap();
        assert!((above.reference_torque_nm() - (210.0 + 2.0 - 4.0)).abs() < 1e-9);
        let cut = EngineEcm::new(params, 0.0, fired(0.0, 3500.0)).unwrap();
        assert_eq!(cut.reference_torque_nm(), cut.true_crankshaft_torque_nm());
    }

    #[test]
    fn changing_step_sizes_use_their_own_decay() {
        let params = EngineEcmParams::default();
        let t = params.time_constant_s;
        let mut e = EngineEcm::new(params, 0.0, fired(100.0, 2000.0)).unwrap();
        // τ ← τ* + (τ − τ*)·exp(−h/T) by hand, τ* = 200 N.m (below full load at 2000 rpm).
        let mut expected = 100.0;
        for h in [0.01, 0.01, 0.02, 0.005, 0.005, 0.01, 0.02] {
            e.do_step(fired(200.0, 2000.0), h).unwrap();
            expected = 200.0 + (expected - 200.0) * (-h / t).exp();
            assert_eq!(
                e.true_crankshaft_torque_nm().to_bits(),
                expected.to_bits(),
                "{h}"
            );
        }
    }

    #[test]
    fn delay_of_three_steps_is_a_shift_of_three_samples() {
        let params = EngineEcmParams {
            gain_error: 0.0,
            vvt_step_nm: 0.0,
            can_delay_s: 0.03,
            ..Default::default()
        };
        let mut e = EngineEcm::new(params, 0.0, fired(100.0, 2000.0)).unwrap();
        let mut truth = vec![e.true_crankshaft_torque_nm()];
        let mut reference = vec![e.reference_torque_nm()];
        for k in 0..50 {
            let request = if k < 5 { 100.0 } else { 250.0 };
            e.do_step(fired(request, 2000.0), 0.01).unwrap();
            truth.push(e.true_crankshaft_torque_nm());
            reference.push(e.reference_torque_nm());
        }
        for k in 0..reference.len() {
            let expected = truth[k.saturating_sub(3)];
            assert_eq!(reference[k], expected, "sample {k}");
        }
        // The delay line stays short.
        assert!(e.history.len() <= 5);
    }

    #[test]
    fn fractional_delay_interpolates_linearly() {
        let params = EngineEcmParams {
            gain_error: 0.0,
            vvt_step_nm: 0.0,
            can_delay_s: 0.015,
            ..Default::default()
        };
        let mut e = EngineEcm::new(params, 0.0, fired(100.0, 2000.0)).unwrap();
        let mut truth = vec![e.true_crankshaft_torque_nm()];
        for _ in 0..4 {
            e.do_step(fired(250.0, 2000.0), 0.01).unwrap();
            truth.push(e.true_crankshaft_torque_nm());
        }
        // t = 0.04: query 0.025, halfway between samples 2 and 3.
        let expected = 0.5 * (truth[2] + truth[3]);
        assert!((e.reference_torque_nm() - expected).abs() < 1e-9);
    }

    #[test]
    fn snapshot_restores_the_future() {
        let mut a = EngineEcm::new(EngineEcmParams::default(), 0.0, fired(100.0, 2000.0)).unwrap();
        for _ in 0..7 {
            a.do_step(fired(300.0, 2500.0), 0.01).unwrap();
        }
        let mut b = EngineEcm::from_snapshot(a.params().clone(), &a.snapshot()).unwrap();
        for _ in 0..7 {
            a.do_step(fired(0.0, 2600.0), 0.01).unwrap();
            b.do_step(fired(0.0, 2600.0), 0.01).unwrap();
            assert_eq!(a.reference_torque_nm(), b.reference_torque_nm());
        }
        assert_eq!(a, b);
    }

    #[test]
    fn bad_parameters_are_named() {
        let params = EngineEcmParams {
            can_delay_s: -0.1,
            ..Default::default()
        };
        match EngineEcm::new(params, 0.0, fired(1.0, 1000.0)) {
            Err(PlantError::Parameter { name, .. }) => assert_eq!(name, "ecm.canDelay"),
            other => panic!("{other:?}"),
        }
    }
}
