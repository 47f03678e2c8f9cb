//! Engine and ECM: the torque the engine produces (the truth) and the torque the ECM reports.
//!
//! # Engine (truth)
//!
//! `trueCrankshaftTorque` τ is the torque produced at the crankshaft with the engine's own
//! inertia excluded (the quantity the ECM claims to report). It is the air-path torque `τ_a`
//! less the reduction the spark retard achieves. `τ_a` follows a target with a first-order lag
//! of time constant `T` (`engine.timeConstant`):
//!
//! `dτ_a/dt = (τ* − τ_a)/T`, with `τ* = min(τ_req, τ_FL(ω_e))` when fired (`τ_req > 0`) and
//! `τ* = −D(ω_e)` in fuel cut (`τ_req ≤ 0`), `τ_FL` the full-load curve and `D` the fuel-cut
//! drag of [`crate::vehicle_data`].
//!
//! During a shift's inertia phase the gearbox control requests a torque reduction
//! `torqueIntervention` `I ≥ 0`. The ECM retards the spark, which acts within a few
//! combustions: the spark reduction `Δ_s` follows `I` with its own lag
//! `T_s` (`engine.interventionTimeConstant`, 20 ms; 0 = at once),
//! `dΔ_s/dt = (I − Δ_s)/T_s`. The torque cannot fall below the drag of the unfired engine,
//! so when fired `τ = τ_a − Δ`, `Δ = min(Δ_s, max(τ_a + D(ω_e), 0))` (the achieved reduction),
//! i.e. `τ = max(τ_a − Δ_s, −D)` whenever `τ_a ≥ −D`; in fuel cut there is no spark to retard:
//! `Δ = 0`, `τ = τ_a`.
//!
//! The inputs are held constant over a communication step, so the targets are constant over
//! the step and every lag is integrated exactly: `x(t + h) = x* + (x(t) − x*)·e^(−h/T_x)`. At
//! initialization each state starts at its target (the engine is already producing the
//! requested torque).
//!
//! # ECM model (reference)
//!
//! The ECM computes the crankshaft torque as indicated torque minus its friction model, from its
//! own model of the air path: `τ̂_a` follows the same target `τ*` with the ECM's time constant
//! `T_m` (`ecm.modelTimeConstant`, 0.06 s by default; 0 = no separate model, `τ̂_a = τ_a`), so during
//! a tip-in with `T_m < T` the reference leads the truth. The lead is indistinguishable from a
//! shorter transport delay: with `T_m = 0.06 s` against `T = 0.1 s` the DVM's delay estimate
//! on scenario 1 reads about −4 ms instead of the 30 ms CAN delay (the demo compares it with
//! the delay the ECM's signal shows against the truth). It knows the spark it commands but models the
//! reduction with the relative error `e_i` (`ecm.interventionError`: the torque-vs-spark model
//! is least accurate far from optimum spark): the modeled reduction is `(1 + e_i)·Δ`.
//! An error of its friction model, `e_f(ω) = ecm.frictionError + ecm.frictionErrorSlope·ω`
//! (positive: the ECM underestimates the friction), appears fired and in fuel cut.
//!
//! The undelayed modeled torque at sample k is, when fired,
//! `r_k = (τ̂_a − (1 + e_i)·Δ)·(1 + ecm.gainError) + ecm.offset + e_vvt + e_f(ω_e)`,
//! `e_vvt = +ecm.vvtStep` below `ecm.vvtSpeed` and `−ecm.vvtStep` at or above it; in fuel
//! cut the ECM's drag model is exact but for the friction error: `r_k = τ̂_a + e_f(ω_e)` (a
//! coast calibration absorbs `e_f`, as it would in a car). The mode and the engine speed used
//! for sample k are the inputs held over the step that ends at `t_k` (at `t_0`: the inputs set
//! during initialization). With `T_m = 0`, `e_f = 0` and no intervention this is
//! `τ_k·(1 + gainError) + offset + e_vvt` fired and `τ_k` in fuel cut, bit for bit.
//!
//! # CAN
//!
//! `referenceTorque` is a [`CanSignal`] fed with the samples `(t_k, r_k)` (see
//! [`crate::measurement::can`]): frames every `c` (`ecm.canCycle`, 10 ms) from `t_0`, frame n
//! visible at `a_n = t_0 + n·c + j_n` (jitter `j_n` uniform in `(−J, J]`, `J` = `ecm.canJitter`,
//! default 0, drawn from the channel-0 stream of `seed`, see [`crate::measurement`]), carrying
//! `r̃(a_n − d)` (`d` = `ecm.canDelay`) quantized to `ecm.canResolution` (default 0.5 N·m; 0 =
//! none), where `r̃` is the piecewise-linear interpolant through the samples and `r̃(t) = r_0`
//! for `t ≤ t_0`. `referenceTorque(t_k)` is the newest frame visible at `t_k`.
//!
//! With a fixed step `h = c`, `J = 0` and resolution 0 this is `referenceTorque(t_k) =
//! r̃(t_k − d)`; with `d = m·h` exactly `referenceTorque_k = r_{k−m}` (`r_0` for `k < m`): a pure
//! delay of `m` samples. Times within 1e-9·max(1, |t|) s of each other count as the same
//! instant. The default jitter is 0, so the reference of scenario 1 stays on the 10 ms grid
//! and comparable sample for sample.
//!
//! No output depends directly on the inputs at the same instant (both are functions of the
//! state), so coupling `trueCrankshaftTorque → Driveline → engineSpeed → EngineEcm` has no
//! algebraic loop.

use crate::math::exp;
use crate::measurement::{CanParams, CanSignal, CanState, channel_seed};
use crate::vehicle_data::{fuel_cut_drag_nm, full_load_torque_nm};
use crate::{PlantError, check};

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
    /// `ecm.frictionError` [N·m].
    pub friction_error_nm: f64,
    /// `ecm.frictionErrorSlope` [N·m·s/rad] (1 N·m per 1000 rpm = 0.0095493 N·m·s/rad).
    pub friction_error_slope_nm_s_per_rad: f64,
    /// `ecm.modelTimeConstant` \[s\]; 0 = the truth's lag.
    pub model_time_constant_s: f64,
    /// `ecm.interventionError` \[1\].
    pub intervention_error: f64,
    /// `engine.interventionTimeConstant` \[s\]; 0 = at once.
    pub intervention_time_constant_s: f64,
    /// `ecm.canCycle` \[s\].
    pub can_cycle_s: f64,
    /// `ecm.canResolution` [N·m]; 0 = none.
    pub can_resolution_nm: f64,
    /// `ecm.canJitter` \[s\]; 0 = none.
    pub can_jitter_s: f64,
    /// `seed` of the CAN jitter.
    pub seed: u64,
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
            friction_error_nm: 0.0,
            friction_error_slope_nm_s_per_rad: 0.0,
            model_time_constant_s: 0.06,
            intervention_error: 0.15,
            intervention_time_constant_s: 0.02,
            can_cycle_s: 0.01,
            can_resolution_nm: 0.5,
            can_jitter_s: 0.0,
            seed: 1,
        }
    }
}

impl EngineEcmParams {
    /// These parameters for the unit `unit` ([`crate::variation`]): its ECM gain factor on
    /// top of `ecm.gainError` (`(1 + g)·f − 1`), its offset and friction-model error added to
    /// `ecm.offset` and `ecm.frictionError`.
    pub fn for_unit(&self, unit: &crate::variation::UnitVariation) -> Self {
        Self {
            gain_error: (1.0 + self.gain_error) * unit.ecm_torque_gain_factor - 1.0,
            offset_nm: self.offset_nm + unit.ecm_torque_offset_nm,
            friction_error_nm: self.friction_error_nm + unit.ecm_friction_error_nm,
            ..self.clone()
        }
    }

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
        })?;
        check(
            "ecm.frictionError",
            self.friction_error_nm,
            "finite",
            |_| true,
        )?;
        check(
            "ecm.frictionErrorSlope",
            self.friction_error_slope_nm_s_per_rad,
            "a finite number",
            |_| true,
        )?;
        check(
            "ecm.modelTimeConstant",
            self.model_time_constant_s,
            ">= 0",
            |v| v >= 0.0,
        )?;
        check(
            "ecm.interventionError",
            self.intervention_error,
            "> -1",
            |v| v > -1.0,
        )?;
        check(
            "engine.interventionTimeConstant",
            self.intervention_time_constant_s,
            ">= 0",
            |v| v >= 0.0,
        )?;
        check("ecm.canCycle", self.can_cycle_s, ">= 0 s", |v| v >= 0.0)?;
        check("ecm.canResolution", self.can_resolution_nm, ">= 0", |v| {
            v >= 0.0
        })?;
        let cycle = self.can_cycle_s;
        check(
            "ecm.canJitter",
            self.can_jitter_s,
            ">= 0 and below half of ecm.canCycle (0 with a 0 cycle)",
            |v| v == 0.0 || (v > 0.0 && 2.0 * v < cycle),
        )
    }

    /// The CAN signal's parameters.
    fn can(&self) -> CanParams {
        CanParams {
            cycle_s: self.can_cycle_s,
            jitter_s: self.can_jitter_s,
            resolution: self.can_resolution_nm,
            delay_s: self.can_delay_s,
        }
    }

    /// The friction model's error `e_f(ω)` [N·m].
    pub fn friction_error_at_nm(&self, engine_speed_rad_s: f64) -> f64 {
        self.friction_error_nm + self.friction_error_slope_nm_s_per_rad * engine_speed_rad_s
    }
}

/// Inputs, held over a communication step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineEcmInputs {
    /// `torqueRequest` [N·m]; ≤ 0 means fuel cut.
    pub torque_request_nm: f64,
    /// `engineSpeed` [rad/s].
    pub engine_speed_rad_s: f64,
    /// `torqueIntervention` [N·m], ≥ 0: the reduction the gearbox control requests.
    pub torque_intervention_nm: f64,
}

/// The time-varying part of an [`EngineEcm`].
#[derive(Debug, Clone, PartialEq)]
pub struct EngineEcmSnapshot {
    pub time_s: f64,
    /// `τ` [N·m].
    pub torque_nm: f64,
    /// `τ_a` [N·m].
    pub air_torque_nm: f64,
    /// `τ̂_a` [N·m].
    pub model_air_torque_nm: f64,
    /// `Δ_s` [N·m].
    pub spark_reduction_nm: f64,
    /// The CAN signal of `referenceTorque`.
    pub can: CanState<f64>,
}

/// The engine + ECM model.
#[derive(Debug, Clone, PartialEq)]
pub struct EngineEcm {
    params: EngineEcmParams,
    time_s: f64,
    /// `τ`, `τ_a`, `τ̂_a`, `Δ_s` [N·m].
    torque_nm: f64,
    air_torque_nm: f64,
    model_air_torque_nm: f64,
    spark_reduction_nm: f64,
    can: CanSignal,
    /// `exp(−h/T)`, `exp(−h/T_m)`, `exp(−h/T_s)`.
    decay: [StepDecay; 3],
}

/// A lag's factor `exp(−h/T)` for the step size `h` of the last step, so that a run of equal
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
                let decay = exp(-step_s / time_constant_s);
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

/// `x* + (x − x*)·decay`: the exact step of a first-order lag with a held target.
fn lag_step(x: f64, target: f64, decay: f64) -> f64 {
    target + (x - target) * decay
}

impl EngineEcm {
    /// Starts at `start_time_s` with the engine at its target for `inputs`.
    pub fn new(
        params: EngineEcmParams,
        start_time_s: f64,
        inputs: EngineEcmInputs,
    ) -> Result<Self, PlantError> {
        params.validate()?;
        check_inputs(inputs)?;
        let air = target_torque_nm(inputs);
        let can = CanSignal::new(params.can(), channel_seed(params.seed, 0))?;
        let mut model = Self {
            params,
            time_s: start_time_s,
            torque_nm: air,
            air_torque_nm: air,
            model_air_torque_nm: air,
            spark_reduction_nm: inputs.torque_intervention_nm,
            can,
            decay: [StepDecay::default(); 3],
        };
        model.torque_nm = model.reduced_torque_nm(inputs);
        let r0 = model.undelayed_reference_nm(inputs);
        model.can.update(start_time_s, r0)?;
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

    /// The reduction the spark retard achieves, `Δ` [N·m], in the current state.
    fn achieved_reduction_nm(&self, inputs: EngineEcmInputs) -> f64 {
        achieved_reduction_nm(self.air_torque_nm, self.spark_reduction_nm, inputs)
    }

    /// `τ = τ_a − Δ` [N·m].
    fn reduced_torque_nm(&self, inputs: EngineEcmInputs) -> f64 {
        self.air_torque_nm - self.achieved_reduction_nm(inputs)
    }

    /// The ECM model before the CAN for the current state and the given (held) inputs.
    fn undelayed_reference_nm(&self, inputs: EngineEcmInputs) -> f64 {
        let p = &self.params;
        let friction = p.friction_error_at_nm(inputs.engine_speed_rad_s);
        if is_fuel_cut(inputs) {
            self.model_air_torque_nm + friction
        } else {
            let vvt = if inputs.engine_speed_rad_s < p.vvt_speed_rad_s {
                p.vvt_step_nm
            } else {
                -p.vvt_step_nm
            };
            let reduction = (1.0 + p.intervention_error) * self.achieved_reduction_nm(inputs);
            (self.model_air_torque_nm - reduction) * (1.0 + p.gain_error)
                + p.offset_nm
                + vvt
                + friction
        }
    }

    /// `referenceTorque` [N·m] at the current time (the CAN signal).
    pub fn reference_torque_nm(&self) -> f64 {
        self.can.value()
    }

    /// Everything that evolves in time, for saving and restoring (FMU states).
    pub fn snapshot(&self) -> EngineEcmSnapshot {
        EngineEcmSnapshot {
            time_s: self.time_s,
            torque_nm: self.torque_nm,
            air_torque_nm: self.air_torque_nm,
            model_air_torque_nm: self.model_air_torque_nm,
            spark_reduction_nm: self.spark_reduction_nm,
            can: self.can.snapshot(),
        }
    }

    /// A model with `params` in the state of `snapshot`.
    pub fn from_snapshot(
        params: EngineEcmParams,
        snapshot: &EngineEcmSnapshot,
    ) -> Result<Self, PlantError> {
        params.validate()?;
        if snapshot.can.held.is_none() {
            return Err(PlantError::Parameter {
                name: "FMU state",
                expected: "a CAN signal that has a value",
                actual: "one without".into(),
            });
        }
        let can = CanSignal::from_snapshot(params.can(), &snapshot.can)?;
        Ok(Self {
            params,
            time_s: snapshot.time_s,
            torque_nm: snapshot.torque_nm,
            air_torque_nm: snapshot.air_torque_nm,
            model_air_torque_nm: snapshot.model_air_torque_nm,
            spark_reduction_nm: snapshot.spark_reduction_nm,
            can,
            decay: [StepDecay::default(); 3],
        })
    }

    /// Advances by `step_s` with the inputs held; feeds the new sample to the CAN signal.
    pub fn do_step(&mut self, inputs: EngineEcmInputs, step_s: f64) -> Result<(), PlantError> {
        check("communicationStepSize", step_s, "> 0", |v| v > 0.0)?;
        check_inputs(inputs)?;
        let p = &self.params;
        let target = target_torque_nm(inputs);
        let decay = self.decay[0].factor(step_s, p.time_constant_s);
        self.air_torque_nm = lag_step(self.air_torque_nm, target, decay);
        self.model_air_torque_nm = if p.model_time_constant_s > 0.0 {
            let decay = self.decay[1].factor(step_s, p.model_time_constant_s);
            lag_step(self.model_air_torque_nm, target, decay)
        } else {
            self.air_torque_nm
        };
        let request = inputs.torque_intervention_nm;
        self.spark_reduction_nm = if p.intervention_time_constant_s > 0.0 {
            let decay = self.decay[2].factor(step_s, p.intervention_time_constant_s);
            lag_step(self.spark_reduction_nm, request, decay)
        } else {
            request
        };
        self.torque_nm = self.reduced_torque_nm(inputs);
        let time_s = self.time_s + step_s;
        let r = self.undelayed_reference_nm(inputs);
        self.can.update(time_s, r)?;
        self.time_s = time_s;
        Ok(())
    }
}

/// Checks the inputs a caller passes: `torqueIntervention` must be ≥ 0.
fn check_inputs(inputs: EngineEcmInputs) -> Result<(), PlantError> {
    check(
        "torqueRequest",
        inputs.torque_request_nm,
        "a finite number",
        |_| true,
    )?;
    check(
        "engineSpeed",
        inputs.engine_speed_rad_s,
        "a finite number",
        |_| true,
    )?;
    check(
        "torqueIntervention",
        inputs.torque_intervention_nm,
        ">= 0 N.m",
        |v| v >= 0.0,
    )
}

fn is_fuel_cut(inputs: EngineEcmInputs) -> bool {
    inputs.torque_request_nm <= 0.0
}

/// The air path's target `τ*` [N·m] for the inputs.
pub fn target_torque_nm(inputs: EngineEcmInputs) -> f64 {
    if is_fuel_cut(inputs) {
        -fuel_cut_drag_nm(inputs.engine_speed_rad_s)
    } else {
        inputs
            .torque_request_nm
            .min(full_load_torque_nm(inputs.engine_speed_rad_s))
    }
}

/// The reduction `Δ = min(Δ_s, max(τ_a + D(ω_e), 0))` [N·m] the spark retard `Δ_s` achieves
/// on the air-path torque `τ_a` when fired; 0 in fuel cut.
fn achieved_reduction_nm(
    air_torque_nm: f64,
    spark_reduction_nm: f64,
    inputs: EngineEcmInputs,
) -> f64 {
    if is_fuel_cut(inputs) {
        0.0
    } else {
        let headroom = (air_torque_nm + fuel_cut_drag_nm(inputs.engine_speed_rad_s)).max(0.0);
        spark_reduction_nm.min(headroom)
    }
}

/// `trueCrankshaftTorque` [N·m] at initialization for `inputs` (every state at its target).
pub fn initial_torque_nm(inputs: EngineEcmInputs) -> f64 {
    let air = target_torque_nm(inputs);
    air - achieved_reduction_nm(air, inputs.torque_intervention_nm, inputs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rpm_to_rad_s;

    fn fired(request: f64, rpm: f64) -> EngineEcmInputs {
        EngineEcmInputs {
            torque_request_nm: request,
            engine_speed_rad_s: rpm_to_rad_s(rpm),
            torque_intervention_nm: 0.0,
        }
    }

    fn with_intervention(inputs: EngineEcmInputs, intervention_nm: f64) -> EngineEcmInputs {
        EngineEcmInputs {
            torque_intervention_nm: intervention_nm,
            ..inputs
        }
    }

    /// No model lag of its own, no quantization: the reference is the truth's exact image.
    fn plain() -> EngineEcmParams {
        EngineEcmParams {
            model_time_constant_s: 0.0,
            can_resolution_nm: 0.0,
            ..Default::default()
        }
    }

    /// No ECM error and no delay: the reference shows each new effect alone.
    fn exact() -> EngineEcmParams {
        EngineEcmParams {
            gain_error: 0.0,
            vvt_step_nm: 0.0,
            can_delay_s: 0.0,
            ..plain()
        }
    }

    #[test]
    fn first_order_lag_reaches_63_percent_after_one_time_constant() {
        let params = EngineEcmParams {
            can_delay_s: 0.0,
            ..plain()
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
            ..plain()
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
            ..plain()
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
        // The CAN signal keeps only the frames in flight.
        assert!(e.snapshot().can.in_flight.len() <= 5);
    }

    #[test]
    fn fractional_delay_interpolates_linearly() {
        let params = EngineEcmParams {
            gain_error: 0.0,
            vvt_step_nm: 0.0,
            can_delay_s: 0.015,
            ..plain()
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
    fn friction_error_shows_fired_and_in_fuel_cut() {
        // e_f = 4 N.m + 0.01 N.m.s/rad · ω; at 3000 rpm (314.159 rad/s): 7.14159 N.m.
        let params = EngineEcmParams {
            friction_error_nm: 4.0,
            friction_error_slope_nm_s_per_rad: 0.01,
            ..exact()
        };
        let e_f = 4.0 + 0.01 * rpm_to_rad_s(3000.0);
        let cut = EngineEcm::new(params.clone(), 0.0, fired(0.0, 3000.0)).unwrap();
        // Fuel cut at 3000 rpm: τ = −27.3 N.m, r = τ + e_f = −20.15841 N.m.
        assert!((cut.true_crankshaft_torque_nm() + 27.3).abs() < 1e-9);
        assert!((cut.reference_torque_nm() - (-27.3 + e_f)).abs() < 1e-9);
        assert!((cut.reference_torque_nm() + 20.158407).abs() < 1e-6);
        let on = EngineEcm::new(params, 0.0, fired(150.0, 3000.0)).unwrap();
        assert!((on.reference_torque_nm() - (150.0 + e_f)).abs() < 1e-9);
    }

    #[test]
    fn the_reference_leads_the_truth_during_a_tip_in() {
        // 100 → 200 N.m at 2000 rpm; T = 0.1 s, T_m = 0.06 s. After 0.1 s:
        // τ = 200 − 100·e^(−1) = 163.21 N.m, r = 200 − 100·e^(−0.1/0.06) = 181.11 N.m.
        let params = EngineEcmParams {
            model_time_constant_s: 0.06,
            ..exact()
        };
        let mut e = EngineEcm::new(params, 0.0, fired(100.0, 2000.0)).unwrap();
        for _ in 0..10 {
            e.do_step(fired(200.0, 2000.0), 0.01).unwrap();
            assert!(e.reference_torque_nm() > e.true_crankshaft_torque_nm());
        }
        assert!((e.true_crankshaft_torque_nm() - 163.212056).abs() < 1e-6);
        assert!((e.reference_torque_nm() - 181.112440).abs() < 1e-6);
        // Settled, both agree again.
        for _ in 0..200 {
            e.do_step(fired(200.0, 2000.0), 0.01).unwrap();
        }
        assert!((e.reference_torque_nm() - e.true_crankshaft_torque_nm()).abs() < 1e-6);
    }

    #[test]
    fn an_intervention_step_acts_fast_and_is_modeled_with_its_error() {
        // 200 N.m at 2000 rpm, a request of 80 N.m from t = 0, T_s = 20 ms, e_i = 0.15:
        // Δ = 80·(1 − e^(−t/0.02)), τ = 200 − Δ, r = 200 − 1.15·Δ.
        let params = EngineEcmParams {
            intervention_error: 0.15,
            intervention_time_constant_s: 0.02,
            ..exact()
        };
        let inputs = with_intervention(fired(200.0, 2000.0), 80.0);
        let mut e = EngineEcm::new(params, 0.0, fired(200.0, 2000.0)).unwrap();
        for k in 1..=10 {
            e.do_step(inputs, 0.01).unwrap();
            let delta = 80.0 * (1.0 - (-(k as f64) * 0.01 / 0.02).exp());
            assert!((e.true_crankshaft_torque_nm() - (200.0 - delta)).abs() < 1e-9);
            assert!((e.reference_torque_nm() - (200.0 - 1.15 * delta)).abs() < 1e-9);
        }
        // After one T_s: 200 − 80·(1 − e^(−1)) = 149.43 N.m.
        let mut one = EngineEcm::new(e.params().clone(), 0.0, fired(200.0, 2000.0)).unwrap();
        one.do_step(inputs, 0.02).unwrap();
        assert!((one.true_crankshaft_torque_nm() - 149.430355).abs() < 1e-6);
        // Released: back to 200 N.m with the same lag.
        for _ in 0..100 {
            e.do_step(fired(200.0, 2000.0), 0.01).unwrap();
        }
        assert!((e.true_crankshaft_torque_nm() - 200.0).abs() < 1e-9);
    }

    #[test]
    fn an_intervention_stops_at_the_drag_and_does_nothing_in_fuel_cut() {
        let params = EngineEcmParams {
            intervention_time_constant_s: 0.0,
            ..exact()
        };
        // 500 N.m requested off 100 N.m at 2000 rpm: τ = −D = −(18 + 5 + 0.8) = −23.8 N.m.
        let big = with_intervention(fired(100.0, 2000.0), 500.0);
        let e = EngineEcm::new(params.clone(), 0.0, big).unwrap();
        assert!((e.true_crankshaft_torque_nm() + 23.8).abs() < 1e-9);
        assert_eq!(initial_torque_nm(big), e.true_crankshaft_torque_nm());
        // The ECM models the achieved reduction (123.8 N.m) with its 15 % error.
        assert!((e.reference_torque_nm() - (100.0 - 1.15 * 123.8)).abs() < 1e-9);
        let cut = with_intervention(fired(0.0, 2000.0), 50.0);
        let e = EngineEcm::new(params, 0.0, cut).unwrap();
        assert!((e.true_crankshaft_torque_nm() + 23.8).abs() < 1e-9);
        assert_eq!(e.reference_torque_nm(), e.true_crankshaft_torque_nm());
    }

    #[test]
    fn the_reference_is_quantized_to_the_can_resolution() {
        let params = EngineEcmParams {
            can_resolution_nm: 0.5,
            ..exact()
        };
        for (request, expected) in [(123.4, 123.5), (123.2, 123.0), (123.25, 123.5)] {
            let e = EngineEcm::new(params.clone(), 0.0, fired(request, 2000.0)).unwrap();
            assert_eq!(e.reference_torque_nm(), expected, "{request}");
        }
        // The default ECM: 250 N.m below 3000 rpm reads 1.02·250 + 3 = 258 (on the grid), and
        // 251.1 N.m reads 259.122 → 259.0.
        let e = EngineEcm::new(EngineEcmParams::default(), 0.0, fired(251.1, 2000.0)).unwrap();
        assert_eq!(e.reference_torque_nm(), 259.0);
    }

    #[test]
    fn jitter_moves_frames_reproducibly_within_its_bound() {
        let params = EngineEcmParams {
            can_jitter_s: 0.002,
            ..exact()
        };
        let run = |seed| {
            let p = EngineEcmParams {
                seed,
                ..params.clone()
            };
            let mut e = EngineEcm::new(p, 0.0, fired(10.0, 2000.0)).unwrap();
            let mut changes = Vec::new();
            let mut last = e.reference_torque_nm();
            for k in 1..=10_000 {
                // A request ramp, so every frame carries a new value.
                e.do_step(fired(10.0 + 0.1 * k as f64, 2000.0), 1e-4)
                    .unwrap();
                if e.reference_torque_nm() != last {
                    changes.push(k as f64 * 1e-4);
                }
                last = e.reference_torque_nm();
            }
            changes
        };
        let a = run(1);
        assert_eq!(a, run(1));
        assert_ne!(a, run(2));
        let off_grid = a
            .iter()
            .map(|t| (t - (t / 0.01).round() * 0.01).abs())
            .fold(0.0, f64::max);
        assert!(
            off_grid <= 0.002 + 1e-4 + 1e-9 && off_grid > 0.0005,
            "{off_grid}"
        );
    }

    #[test]
    fn snapshot_restores_the_future() {
        let mut a = EngineEcm::new(EngineEcmParams::default(), 0.0, fired(100.0, 2000.0)).unwrap();
        for _ in 0..7 {
            a.do_step(with_intervention(fired(300.0, 2500.0), 40.0), 0.01)
                .unwrap();
        }
        let mut b = EngineEcm::from_snapshot(a.params().clone(), &a.snapshot()).unwrap();
        for k in 0..7 {
            let inputs = with_intervention(fired(0.0, 2600.0), 10.0 * k as f64);
            a.do_step(inputs, 0.01).unwrap();
            b.do_step(inputs, 0.01).unwrap();
            assert_eq!(a.reference_torque_nm(), b.reference_torque_nm());
        }
        assert_eq!(a, b);
    }

    #[test]
    fn bad_parameters_and_inputs_are_named() {
        let params = EngineEcmParams {
            can_delay_s: -0.1,
            ..Default::default()
        };
        match EngineEcm::new(params, 0.0, fired(1.0, 1000.0)) {
            Err(PlantError::Parameter { name, .. }) => assert_eq!(name, "ecm.canDelay"),
            other => panic!("{other:?}"),
        }
        let params = EngineEcmParams {
            can_jitter_s: 0.006,
            ..Default::default()
        };
        match EngineEcm::new(params, 0.0, fired(1.0, 1000.0)) {
            Err(PlantError::Parameter { name, .. }) => assert_eq!(name, "ecm.canJitter"),
            other => panic!("{other:?}"),
        }
        let mut e = EngineEcm::new(EngineEcmParams::default(), 0.0, fired(1.0, 1000.0)).unwrap();
        let before = e.clone();
        match e.do_step(with_intervention(fired(1.0, 1000.0), -1.0), 0.01) {
            Err(PlantError::Parameter { name, actual, .. }) => {
                assert_eq!(name, "torqueIntervention");
                assert_eq!(actual, "-1");
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(e, before);
    }
}
