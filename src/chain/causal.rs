//! The causal (online) chain: the state machine `CrankshaftTorqueDVM.fmu` wraps.
//!
//! Timing: after the inputs of communication point `t_k` are known,
//! [`CausalChain::evaluate`] returns the outputs of sample `k` — filters and differences
//! updated with sample `k` on top of the memories of samples `0…k−1` — **without**
//! changing those memories; it may be called any number of times. [`CausalChain::commit`]
//! makes the last evaluated sample part of the memories (what `fmi2DoStep(t_k, h)` does);
//! [`CausalChain::commit_at`] does so at a time that may differ from the evaluated one by
//! rounding (an importer's own communication point).
//!
//! * Steps: each sample runs with its actual step `h_k = t_k − t_{k−1}`, any sequence of
//!   them. A step that agrees with the step of the previous sample to
//!   [`STEP_REUSE_TOLERANCE`] relative, or to the rounding of the times themselves
//!   ([`TIME_ROUNDING_ULPS`] units in the last place of `t_k`: `t_k = t_0 + k·h` computed in
//!   floating point jitters in its last bits, which after 10⁵ s of 10 ms steps exceeds the
//!   relative tolerance), is taken as that same step, so a run of equal steps uses one
//!   value of `h` bit for bit, whichever way the importer computes its points. The step in
//!   use is part of the state, so a restored state continues exactly as the original would.
//! * Filters: the Butterworth low-pass of `filter.order` / `filter.cutoffFrequency`
//!   discretized for the step of each sample ([`crate::signal::step_filter`]: bilinear
//!   transform pre-warped at the cutoff, equal to `scipy.signal.butter` + `sosfilt` at a
//!   constant step). Its memory is the prototype's continuous state, which a change of step
//!   carries over unchanged; the discretization of the last step is cached, so equal steps
//!   cost no design. Each filter starts in the steady state of its first sample, so a
//!   constant input gives exactly itself from the first sample on, over any steps. A step
//!   whose Nyquist frequency is below the cutoff (within
//!   [`crate::signal::step_filter::PREWARP_LIMIT_OF_NYQUIST`]) is filtered as the longest
//!   step the pre-warping allows: bounded, and never refused.
//! * Accelerations: backward differences of the filtered speeds with the same step,
//!   `α_k = (ω_k − ω_{k−1})/h_k`, `α_0 = 0`.
//! * Reference: the same filter, then `referenceDelay` ([`super::DelayLine`]), then the
//!   deviation, relative deviation and band.
//! * Gate: `gate.gear`, lock-up, oil temperature, and no gear change within
//!   `settle_after_shift_s` (a change is seen when the gear differs from the previous
//!   sample's; the gear of sample 0 is not a change).
//! * Non-finite real inputs: the last finite value is used (initially 0, oil 293.15 K) and
//!   `inputValid` is false; the memories never see a non-finite input.
//! * Times must be finite and strictly increasing from commit to commit; otherwise
//!   `evaluate` returns an error and nothing changes.
//!
//! Allocation: none per sample once sample 0 is committed, except the amortized growth of
//! the delay buffer.

use thiserror::Error;

use super::{
    ChainError, ChainOutputs, DelayLine, HELD_INPUTS, INITIAL_HELD, LookupHints, RawSample,
    StageInputs, Tables, compare, compute_stages_from, filter_inputs, gate, hold_inputs,
};
use crate::params::ChainParameters;
use crate::signal::derivative::BackwardDifference;
use crate::signal::step_filter::{StepFilterState, StepSections};

/// A step within this relative difference of the previous sample's step is that step.
pub const STEP_REUSE_TOLERANCE: f64 = 1e-9;

/// A step is also the previous sample's step when it differs from it by at most this many
/// machine epsilons of the sample time (the rounding of `t_k` and `t_{k−1}`).
pub const TIME_ROUNDING_ULPS: f64 = 4.0;

/// Filtered signals, in this order: wheel torque sum, engine, turbine and output speed,
/// reference torque.
const FILTERS: usize = 5;

/// The memories of the causal chain: everything that `fmi2GetFMUstate` must capture.
#[derive(Debug, Clone, PartialEq)]
pub struct CausalState {
    /// Samples committed so far.
    committed: u64,
    /// Time of the last committed sample \[s\].
    previous_time_s: f64,
    /// The step \[s\] the last committed sample ran with (0 before the first step).
    design_step_s: f64,
    /// Last finite value of each guarded real input.
    held: [f64; HELD_INPUTS],
    /// Memories of the five filters (step-independent); empty until sample 0 is committed.
    filters: Vec<StepFilterState>,
    /// Backward differences of the filtered engine, turbine and output speeds.
    derivatives: [BackwardDifference; 3],
    /// Gear of the last committed sample.
    last_gear: i32,
    /// Time of the last gear change \[s\], −∞ when none was seen.
    last_gear_change_s: f64,
    /// The filtered reference, for `referenceDelay`.
    delay: DelayLine,
}

impl Default for CausalState {
    fn default() -> Self {
        Self {
            committed: 0,
            previous_time_s: 0.0,
            design_step_s: 0.0,
            held: INITIAL_HELD,
            filters: Vec::new(),
            derivatives: [BackwardDifference::new(); 3],
            last_gear: 0,
            last_gear_change_s: f64::NEG_INFINITY,
            delay: DelayLine::new(),
        }
    }
}

/// Why state bytes were refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StateError {
    #[error("state bytes: not a crankcheck chain state (bad magic)")]
    Magic,
    #[error("state bytes: version {found}, expected {expected}")]
    Version { found: u32, expected: u32 },
    #[error("state bytes: length {found}, expected {expected}")]
    Length { found: usize, expected: usize },
    #[error("state bytes: {0}")]
    Invalid(String),
    #[error(
        "state does not fit this chain: {found} filter sections per filter, expected {expected} (filter.order differs)"
    )]
    Incompatible { found: usize, expected: usize },
}

const MAGIC: &[u8; 8] = b"CRKDVMST";
const VERSION: u32 = 2;
const HEADER_LEN: usize = 8 + 4 + 8;

struct Writer(Vec<u8>);

impl Writer {
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], StateError> {
        if self.bytes.len() < N {
            return Err(StateError::Invalid("truncated".into()));
        }
        let (head, rest) = self.bytes.split_at(N);
        self.bytes = rest;
        let mut out = [0u8; N];
        out.copy_from_slice(head);
        Ok(out)
    }
    fn f64(&mut self) -> Result<f64, StateError> {
        Ok(f64::from_le_bytes(self.take()?))
    }
    fn u64(&mut self) -> Result<u64, StateError> {
        Ok(u64::from_le_bytes(self.take()?))
    }
    fn count(&mut self, what: &str, max: usize) -> Result<usize, StateError> {
        let n = self.u64()?;
        if n > max as u64 {
            return Err(StateError::Invalid(format!(
                "{what} count {n} exceeds {max}"
            )));
        }
        Ok(n as usize)
    }
}

impl CausalState {
    /// Samples committed so far.
    pub fn committed(&self) -> u64 {
        self.committed
    }

    /// The step \[s\] the last committed sample ran with (0 before the first step).
    pub fn design_step_s(&self) -> f64 {
        self.design_step_s
    }

    /// The state as bytes: magic `CRKDVMST`, version (u32 LE), body length (u64 LE), body
    /// of little-endian u64/f64 values.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer(Vec::new());
        w.u64(self.committed);
        w.f64(self.previous_time_s);
        w.f64(self.design_step_s);
        self.held.iter().for_each(|&v| w.f64(v));
        w.u64(self.filters.len() as u64);
        let sections = self
            .filters
            .first()
            .map_or(0, StepFilterState::section_count);
        w.u64(sections as u64);
        for f in &self.filters {
            f.as_slice().iter().for_each(|&v| w.f64(v));
        }
        for d in &self.derivatives {
            d.to_array().iter().for_each(|&v| w.f64(v));
        }
        w.u64(u64::from(self.last_gear as u32));
        w.f64(self.last_gear_change_s);
        w.u64(self.delay.entries().len() as u64);
        for (t, y) in self.delay.entries() {
            w.f64(t);
            w.f64(y);
        }
        let body = w.0;
        let mut out = Vec::with_capacity(HEADER_LEN + body.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(body.len() as u64).to_le_bytes());
        out.extend_from_slice(&body);
        out
    }

    /// The body of [`CausalState::to_bytes`] after checking the header.
    fn body(bytes: &[u8]) -> Result<&[u8], StateError> {
        if bytes.len() < HEADER_LEN {
            return Err(StateError::Length {
                found: bytes.len(),
                expected: HEADER_LEN,
            });
        }
        if &bytes[..8] != MAGIC {
            return Err(StateError::Magic);
        }
        let mut version = [0u8; 4];
        version.copy_from_slice(&bytes[8..12]);
        let version = u32::from_le_bytes(version);
        if version != VERSION {
            return Err(StateError::Version {
                found: version,
                expected: VERSION,
            });
        }
        let mut len = [0u8; 8];
        len.copy_from_slice(&bytes[12..20]);
        let body_len = u64::from_le_bytes(len);
        let expected = (HEADER_LEN as u64).saturating_add(body_len);
        if expected != bytes.len() as u64 {
            return Err(StateError::Length {
                found: bytes.len(),
                expected: usize::try_from(expected).unwrap_or(usize::MAX),
            });
        }
        Ok(&bytes[HEADER_LEN..])
    }

    /// A state from [`CausalState::to_bytes`]; bad bytes give an error, never a panic.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, StateError> {
        let mut r = Reader {
            bytes: Self::body(bytes)?,
        };
        let committed = r.u64()?;
        let previous_time_s = r.f64()?;
        let design_step_s = r.f64()?;
        let mut held = [0.0; HELD_INPUTS];
        for v in &mut held {
            *v = r.f64()?;
        }
        let n_filters = r.count("filter", FILTERS)?;
        if n_filters != 0 && n_filters != FILTERS {
            return Err(StateError::Invalid(format!(
                "{n_filters} filters, expected 0 or {FILTERS}"
            )));
        }
        let sections = r.count("section", 1 << 16)?;
        let mut filters = Vec::with_capacity(n_filters);
        let mut values = vec![0.0; 1 + 2 * sections];
        for _ in 0..n_filters {
            for v in &mut values {
                *v = r.f64()?;
            }
            filters.push(
                StepFilterState::from_slice(&values)
                    .map_err(|e| StateError::Invalid(e.to_string()))?,
            );
        }
        let mut derivatives = [BackwardDifference::new(); 3];
        for d in &mut derivatives {
            let mut a = [0.0; 3];
            for v in &mut a {
                *v = r.f64()?;
            }
            *d = BackwardDifference::from_array(a);
        }
        let last_gear = r.u64()? as u32 as i32;
        let last_gear_change_s = r.f64()?;
        let n_delay = r.count("delay entry", r.bytes.len() / 16)?;
        let mut entries = Vec::with_capacity(n_delay);
        for _ in 0..n_delay {
            entries.push((r.f64()?, r.f64()?));
        }
        if !r.bytes.is_empty() {
            return Err(StateError::Invalid(format!(
                "{} trailing bytes",
                r.bytes.len()
            )));
        }
        let delay = DelayLine::from_entries(entries).ok_or_else(|| {
            StateError::Invalid("delay buffer times are not finite and increasing".into())
        })?;
        if (committed >= 1) != (n_filters == FILTERS) {
            return Err(StateError::Invalid(format!(
                "{committed} samples committed but {n_filters} filter states"
            )));
        }
        if !(previous_time_s.is_finite() && design_step_s.is_finite() && design_step_s >= 0.0) {
            return Err(StateError::Invalid("times are not finite".into()));
        }
        if let Some(i) = held.iter().position(|v| !v.is_finite()) {
            return Err(StateError::Invalid(format!("held input {i} is not finite")));
        }
        Ok(Self {
            committed,
            previous_time_s,
            design_step_s,
            held,
            filters,
            derivatives,
            last_gear,
            last_gear_change_s,
            delay,
        })
    }
}

/// The last evaluated, not yet committed sample.
#[derive(Debug, Clone)]
struct Pending {
    /// The sample as given (for evaluating it again at another time).
    input: RawSample,
    /// The step \[s\] it ran with (0 for sample 0).
    step_s: f64,
    held: [f64; HELD_INPUTS],
    filter_inputs: [f64; FILTERS],
    filtered: [f64; FILTERS],
}

/// The online chain (see the module documentation).
#[derive(Debug, Clone)]
pub struct CausalChain {
    params: ChainParameters,
    tables: Tables,
    /// The filter discretized for the step it last ran with (a cache: the step is in the
    /// state).
    sections: Option<StepSections>,
    state: CausalState,
    pending: Option<Pending>,
    /// Where the last sample's table lookups fell (search hints only: not part of the
    /// state, they never change a result).
    hints: LookupHints,
}

impl CausalChain {
    /// A chain at its initial state; the parameters are validated.
    pub fn new(params: ChainParameters, tables: Tables) -> Result<Self, ChainError> {
        params.validate()?;
        Ok(Self {
            params,
            tables,
            sections: None,
            state: CausalState::default(),
            pending: None,
            hints: LookupHints::default(),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ChainParameters {
        &self.params
    }

    /// The tables.
    pub fn tables(&self) -> &Tables {
        &self.tables
    }

    /// The step a sample at `time_s` runs with: the previous sample's step when the two
    /// agree to rounding (module documentation), else `time_s − t_{k−1}`.
    fn step_for(&self, time_s: f64) -> f64 {
        let step = time_s - self.state.previous_time_s;
        let previous = self.state.design_step_s;
        let same = previous > 0.0
            && (step - previous).abs()
                <= STEP_REUSE_TOLERANCE * previous
                    + TIME_ROUNDING_ULPS * f64::EPSILON * time_s.abs();
        if same { previous } else { step }
    }

    /// The filter discretized for `step_s` (cached for the last step; a new step reuses the
    /// memory of the old one).
    fn sections_for<'a>(
        sections: &'a mut Option<StepSections>,
        params: &ChainParameters,
        step_s: f64,
    ) -> Result<&'a StepSections, ChainError> {
        let cached = match sections.take() {
            Some(mut s) => {
                if s.step_s().to_bits() != step_s.to_bits() {
                    s.set_step(step_s)?;
                }
                s
            }
            None => StepSections::new(params.filter.order, params.filter.cutoff_hz, step_s)?,
        };
        Ok(sections.insert(cached))
    }

    /// The outputs of the sample `input` on top of the committed memories (which do not
    /// change). Replaces any earlier uncommitted evaluation.
    pub fn evaluate(&mut self, input: &RawSample) -> Result<ChainOutputs, ChainError> {
        let index = self.state.committed;
        let t = input.time_s;
        if !t.is_finite() {
            return Err(ChainError::TimeNotFinite { index, time_s: t });
        }
        let step = t - self.state.previous_time_s;
        if index > 0 && (step.is_nan() || step <= 0.0) {
            return Err(ChainError::TimeNotAdvancing {
                index,
                time_s: t,
                previous_s: self.state.previous_time_s,
            });
        }
        let mut x = *input;
        let mut held = self.state.held;
        let input_valid = hold_inputs(&mut x, &mut held);
        let u = filter_inputs(&self.params.wheel, &x);
        // Sample 0 starts every filter in its steady state: the output is the input.
        let mut y = u;
        let mut step_s = 0.0;
        if index > 0 {
            step_s = self.step_for(t);
            let sos = Self::sections_for(&mut self.sections, &self.params, step_s)?;
            for (y, (f, &u)) in y.iter_mut().zip(self.state.filters.iter().zip(&u)) {
                *y = f.output(sos, u);
            }
        }
        let d = &self.state.derivatives;
        let inputs = StageInputs {
            time_s: t,
            wheel_torque_nm: y[0],
            engine_speed_rad_s: y[1],
            turbine_speed_rad_s: y[2],
            output_speed_rad_s: y[3],
            engine_acceleration_rad_s2: d[0].rate(step_s, y[1]),
            turbine_acceleration_rad_s2: d[1].rate(step_s, y[2]),
            output_acceleration_rad_s2: d[2].rate(step_s, y[3]),
            gear: x.gear,
            oil_temperature_k: x.oil_temperature_k,
            lockup_closed: x.lockup_closed,
        };
        let stages = compute_stages_from(&self.params, &self.tables, &inputs, &mut self.hints);
        let reference = self
            .state
            .delay
            .value_at(self.params.reference_delay_s, t, y[4]);
        let (deviation_nm, relative_deviation, within_tolerance) =
            compare(&self.params, stages.crankshaft_torque_nm, reference);
        let since_change = if index == 0 {
            f64::INFINITY
        } else if x.gear != self.state.last_gear {
            0.0
        } else {
            t - self.state.last_gear_change_s
        };
        self.pending = Some(Pending {
            input: *input,
            step_s,
            held,
            filter_inputs: u,
            filtered: y,
        });
        Ok(ChainOutputs {
            inputs,
            stages,
            reference_filtered_nm: reference,
            deviation_nm,
            relative_deviation,
            within_tolerance,
            evaluation_valid: gate(&self.params, &x, since_change, input_valid),
            input_valid,
        })
    }

    /// Commits the last evaluated sample to the memories.
    pub fn commit(&mut self) -> Result<(), ChainError> {
        let p = self.pending.take().ok_or(ChainError::NothingToCommit)?;
        let s = &mut self.state;
        let time_s = p.input.time_s;
        if s.committed == 0 {
            let sections = self.params.filter.order.div_ceil(2);
            s.filters = p
                .filter_inputs
                .iter()
                .map(|&u| StepFilterState::steady(sections, u))
                .collect();
        } else {
            let sos = Self::sections_for(&mut self.sections, &self.params, p.step_s)?;
            for (f, &u) in s.filters.iter_mut().zip(&p.filter_inputs) {
                f.step(sos, u);
            }
            s.design_step_s = p.step_s;
            if p.input.gear != s.last_gear {
                s.last_gear_change_s = time_s;
            }
        }
        for (d, &y) in s.derivatives.iter_mut().zip(&p.filtered[1..4]) {
            d.update(p.step_s, y);
        }
        s.delay
            .push(self.params.reference_delay_s, time_s, p.filtered[4]);
        s.last_gear = p.input.gear;
        s.held = p.held;
        s.previous_time_s = time_s;
        s.committed += 1;
        Ok(())
    }

    /// Commits the last evaluated sample as taken at `time_s`, which may differ from the
    /// evaluated time (an importer's communication point, equal to it up to rounding).
    ///
    /// The memories are then exactly those of evaluating the sample at `time_s` and
    /// committing it: when the sample's step at `time_s` is the step it ran with (the
    /// rounding of a run of equal steps), no filtered value or difference depends on the
    /// time, and only the time is replaced; otherwise the sample is evaluated again at
    /// `time_s` first.
    pub fn commit_at(&mut self, time_s: f64) -> Result<(), ChainError> {
        let p = self.pending.as_ref().ok_or(ChainError::NothingToCommit)?;
        let (evaluated_s, step_s, input) = (p.input.time_s, p.step_s, p.input);
        if evaluated_s.to_bits() != time_s.to_bits() {
            let same_step = time_s.is_finite()
                && (self.state.committed == 0
                    || self.step_for(time_s).to_bits() == step_s.to_bits());
            if same_step {
                if let Some(p) = self.pending.as_mut() {
                    p.input.time_s = time_s;
                }
            } else {
                self.evaluate(&RawSample { time_s, ..input })?;
            }
        }
        self.commit()
    }

    /// [`CausalChain::evaluate`] then [`CausalChain::commit`].
    pub fn step(&mut self, input: &RawSample) -> Result<ChainOutputs, ChainError> {
        let out = self.evaluate(input)?;
        self.commit()?;
        Ok(out)
    }

    /// The committed memories.
    pub fn state(&self) -> &CausalState {
        &self.state
    }

    /// Replaces the memories (`fmi2SetFMUstate`); an uncommitted evaluation is dropped.
    pub fn set_state(&mut self, state: CausalState) -> Result<(), StateError> {
        let expected = self.params.filter.order.div_ceil(2);
        if let Some(f) = state.filters.first()
            && f.section_count() != expected
        {
            return Err(StateError::Incompatible {
                found: f.section_count(),
                expected,
            });
        }
        self.state = state;
        self.pending = None;
        Ok(())
    }

    /// The committed memories as bytes (`fmi2SerializeFMUstate`).
    pub fn state_bytes(&self) -> Vec<u8> {
        self.state.to_bytes()
    }

    /// Restores memories from [`CausalChain::state_bytes`] (`fmi2DeSerializeFMUstate`).
    pub fn set_state_bytes(&mut self, bytes: &[u8]) -> Result<(), StateError> {
        self.set_state(CausalState::from_bytes(bytes)?)
    }

    /// Back to the initial state (`fmi2Reset`).
    pub fn reset(&mut self) {
        self.state = CausalState::default();
        self.pending = None;
    }
}

/// Steps a fresh [`CausalChain`] over `samples`: what the FMU returns sample by sample.
pub fn run_causal(
    params: &ChainParameters,
    tables: &Tables,
    samples: &[RawSample],
) -> Result<Vec<ChainOutputs>, ChainError> {
    let mut chain = CausalChain::new(params.clone(), tables.clone())?;
    samples.iter().map(|s| chain.step(s)).collect()
}
