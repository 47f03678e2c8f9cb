//! The whole compensation chain: one sample, offline runs and the causal (online) form.
//!
//! * [`compute_stages`]: the pure per-sample function of stages 3–10 on conditioned and
//!   filtered inputs ([`StageInputs`] → [`StageOutputs`]).
//! * [`run_offline`]: a whole recorded signal, zero-phase filtered (or causally, for
//!   comparison with the online form).
//! * [`CausalChain`]: the online state machine the FMU wraps (`evaluate` / `commit`), and
//!   [`run_causal`] stepping it over a whole signal.
//!
//! ```
//! use crankcheck::chain::{CausalChain, RawSample, Tables};
//! use crankcheck::params::ChainParameters;
//! use crankcheck::table::{Axis, Curve, LossMap};
//!
//! let axis = |p: Vec<f64>| Axis::new(p).unwrap();
//! let loss = |c: f64| {
//!     LossMap::from_fn(&[1, 2, 3, 4, 5, 6, 7, 8], axis(vec![353.15]), axis(vec![0.0, 800.0]),
//!         axis(vec![-500.0, 0.0, 500.0]), move |_, _, _, t| c + 0.02 * t.abs())
//! };
//! let tables = Tables {
//!     gearbox_loss: loss(4.0)?,
//!     oil_pump_loss: loss(2.0)?,
//!     converter: Curve::constant(1.0)?,
//!     residual: Curve::constant(0.0)?,
//! };
//! let mut chain = CausalChain::new(ChainParameters::default(), tables)?;
//! for k in 0..3 {
//!     let sample = RawSample {
//!         time_s: 0.01 * k as f64,
//!         wheel_torque_left_nm: 600.0,
//!         wheel_torque_right_nm: -600.0,
//!         engine_speed_rad_s: 250.0,
//!         turbine_speed_rad_s: 250.0,
//!         gearbox_output_speed_rad_s: 250.0 / 1.95,
//!         gear: 3,
//!         oil_temperature_k: 353.15,
//!         lockup_closed: true,
//!         reference_torque_nm: 210.0,
//!     };
//!     let out = chain.evaluate(&sample)?; // fmi2GetReal at t_k
//!     assert!(out.stages.crankshaft_torque_nm > 200.0);
//!     chain.commit()?; // fmi2DoStep(t_k, h)
//! }
//! let saved = chain.state_bytes(); // fmi2SerializeFMUstate
//! chain.set_state_bytes(&saved)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Output names: every field of [`StageOutputs`] and [`ChainOutputs`] that is an FMU output
//! names it in its doc comment (`docs/interface.md`).
//!
//! Gears: a gear without a ratio (neutral 0, or beyond [`crate::params::GEAR_COUNT`])
//! transmits nothing the chain could walk back: the torques from `torque.gearboxInput` on
//! are NaN and `gear_supported` is false. A gear with a ratio but missing from a loss map
//! is computed with that loss taken as 0 and reported by `table_clamped` and
//! `loss_table_missing`.

mod causal;
mod delay;
mod offline;

pub use causal::{CausalChain, CausalState, StateError, run_causal};
pub use delay::DelayLine;
pub use offline::{FilterMode, OfflineError, run_offline, run_offline_with};

use thiserror::Error;

use crate::params::{ChainParameters, ParameterError, WheelSensors};
use crate::signal::filter::FilterError;
use crate::stages::conditioning;
use crate::stages::{
    converter, converter_inertia, engine_inertia, final_drive, gearbox_inertia, gearbox_loss,
    oil_pump, residual,
};
use crate::table::csv::CsvError;
use crate::table::{CellHints, Curve, LossMap};

/// The four lookup tables of the chain (SI axes, see [`crate::table`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Tables {
    /// `L_g`: per gear over (oil temperature \[K\], turbine speed [rad/s], gearbox input torque [N·m]).
    pub gearbox_loss: LossMap,
    /// `L_p`: per gear over (oil temperature \[K\], engine speed [rad/s], converter input torque [N·m]).
    pub oil_pump_loss: LossMap,
    /// `F(SR)`: converter factor over speed ratio (open converter).
    pub converter: Curve,
    /// `Δ(ω_e)`: residual loss [N·m] over engine speed [rad/s].
    pub residual: Curve,
}

impl Tables {
    /// The four tables from their CSV texts, each given as `(source name, text)`; the first
    /// bad one is refused with its name, line and column.
    pub fn from_csv(
        gearbox_loss: (&str, &str),
        oil_pump_loss: (&str, &str),
        converter: (&str, &str),
        residual: (&str, &str),
    ) -> Result<Self, CsvError> {
        Ok(Self {
            gearbox_loss: LossMap::from_csv(gearbox_loss.0, gearbox_loss.1)?,
            oil_pump_loss: LossMap::from_csv(oil_pump_loss.0, oil_pump_loss.1)?,
            converter: Curve::converter_from_csv(converter.0, converter.1)?,
            residual: Curve::residual_from_csv(residual.0, residual.1)?,
        })
    }
}

/// One sample as the FMU receives it: the DVM FMU's raw inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawSample {
    /// Time \[s\] of the sample (the communication point `t_k`).
    pub time_s: f64,
    /// `wheelTorqueLeft` [N·m], raw.
    pub wheel_torque_left_nm: f64,
    /// `wheelTorqueRight` [N·m], raw.
    pub wheel_torque_right_nm: f64,
    /// `engineSpeed` [rad/s].
    pub engine_speed_rad_s: f64,
    /// `turbineSpeed` [rad/s].
    pub turbine_speed_rad_s: f64,
    /// `gearboxOutputSpeed` [rad/s].
    pub gearbox_output_speed_rad_s: f64,
    /// `gear`: engaged gear, 0 neutral, −1 reverse.
    pub gear: i32,
    /// `oilTemperature` \[K\].
    pub oil_temperature_k: f64,
    /// `lockupClosed`.
    pub lockup_closed: bool,
    /// `referenceTorque` [N·m]: the ECM's modeled crankshaft torque.
    pub reference_torque_nm: f64,
}

/// The conditioned and filtered inputs of stages 3–10 for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageInputs {
    pub time_s: f64,
    /// Filtered conditioned wheel torque sum `τ_w` [N·m].
    pub wheel_torque_nm: f64,
    /// Filtered engine speed `ω_e` [rad/s].
    pub engine_speed_rad_s: f64,
    /// Filtered turbine (gearbox input) speed `ω_t` [rad/s].
    pub turbine_speed_rad_s: f64,
    /// Filtered gearbox output speed `ω_o` [rad/s].
    pub output_speed_rad_s: f64,
    /// `α_e` [rad/s²].
    pub engine_acceleration_rad_s2: f64,
    /// `α_t` [rad/s²].
    pub turbine_acceleration_rad_s2: f64,
    /// `α_o` [rad/s²].
    pub output_acceleration_rad_s2: f64,
    pub gear: i32,
    pub oil_temperature_k: f64,
    pub lockup_closed: bool,
}

/// Every intermediate of stages 3–10 for one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageOutputs {
    /// `torque.wheelSum` [N·m]: the filtered conditioned sum fed to stage 3.
    pub wheel_sum_nm: f64,
    /// `torque.gearboxOutput` [N·m]: after final drive and output inertia (stage 3).
    pub gearbox_output_nm: f64,
    /// Gearbox input torque after loss compensation, before gearbox inertia (stage 4) [N·m].
    pub gearbox_mesh_nm: f64,
    /// Gearbox loss added in stage 4 [N·m].
    pub gearbox_loss_nm: f64,
    /// `torque.gearboxInput` [N·m]: after gearbox inertia (stage 5).
    pub gearbox_input_nm: f64,
    /// Converter speed ratio `ω_t/ω_e` used in stage 6.
    pub speed_ratio: f64,
    /// `torque.converterEfficiency` [N·m]: `F(SR)·τ_in` (stage 6).
    pub converter_efficiency_nm: f64,
    /// Oil pump loss added in stage 7 [N·m].
    pub oil_pump_loss_nm: f64,
    /// `torque.oilPump` [N·m]: after oil pump loss (stage 7).
    pub oil_pump_nm: f64,
    /// `torque.converter` [N·m]: after converter inertia (stage 8).
    pub converter_nm: f64,
    /// Residual loss `Δ(ω_e)` [N·m] (stage 9, whether or not it is switched on).
    pub residual_nm: f64,
    /// Engine inertia term `J_e·α_e` [N·m] (stage 10, whether or not it is switched on).
    pub engine_inertia_nm: f64,
    /// `crankshaftTorqueVariant[1..4]` [N·m]: \[1\] no engine inertia, no residual;
    /// \[2\] residual only; \[3\] engine inertia only; \[4\] both.
    pub variants_nm: [f64; 4],
    /// `crankshaftTorque` [N·m]: the variant chosen by `compensateEngineInertia` and
    /// `compensateResidualLoss`.
    pub crankshaft_torque_nm: f64,
    /// `gearboxLossIterations`: fixed-point iterations of stage 4 (see
    /// [`crate::stages::gearbox_loss`] for what is counted).
    pub gearbox_loss_iterations: u32,
    /// Stage 4 met its tolerance by fixed-point iteration.
    pub gearbox_loss_converged: bool,
    /// Stage 4 used the bracketed fallback.
    pub gearbox_loss_fallback: bool,
    /// Fixed-point iterations of stage 7.
    pub oil_pump_loss_iterations: u32,
    /// Stage 7 used the bracketed fallback.
    pub oil_pump_loss_fallback: bool,
    /// `tableClamped`: any table lookup of this sample was clamped (or a loss map lacked
    /// the gear).
    pub table_clamped: bool,
    /// The gear has a ratio (false for neutral): otherwise the torques from
    /// `gearbox_mesh_nm` on are NaN.
    pub gear_supported: bool,
    /// A loss map lacked the gear; its loss was taken as 0.
    pub loss_table_missing: bool,
}

/// The FMU interface's names of the per-sample outputs, in the order the chain's CSV writers use
/// (`processed.csv`, the FMU test references): torques, variants, comparison, flags, count.
pub const OUTPUT_NAMES: [&str; 19] = [
    "crankshaftTorque",
    "torque.wheelSum",
    "torque.gearboxOutput",
    "torque.gearboxInput",
    "torque.converterEfficiency",
    "torque.oilPump",
    "torque.converter",
    "crankshaftTorqueVariant[1]",
    "crankshaftTorqueVariant[2]",
    "crankshaftTorqueVariant[3]",
    "crankshaftTorqueVariant[4]",
    "referenceTorqueFiltered",
    "deviation",
    "relativeDeviation",
    "withinTolerance",
    "evaluationValid",
    "tableClamped",
    "inputValid",
    "gearboxLossIterations",
];

/// How many of [`OUTPUT_NAMES`] are Reals ([`ChainOutputs::real_outputs`]), then flags
/// ([`ChainOutputs::flag_outputs`]); the last name is the iteration count.
pub const REAL_OUTPUT_COUNT: usize = 14;
/// See [`REAL_OUTPUT_COUNT`].
pub const FLAG_OUTPUT_COUNT: usize = 4;
const _: () = assert!(REAL_OUTPUT_COUNT + FLAG_OUTPUT_COUNT + 1 == OUTPUT_NAMES.len());

/// The chain's result for one sample: the stages plus the comparison (the FMU's outputs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainOutputs {
    /// The conditioned, filtered inputs the stages ran on (speeds, accelerations, …).
    pub inputs: StageInputs,
    pub stages: StageOutputs,
    /// `referenceTorqueFiltered` [N·m]: the reference through the same filter (and, online,
    /// `referenceDelay`).
    pub reference_filtered_nm: f64,
    /// `deviation` [N·m]: `crankshaftTorque − referenceTorqueFiltered`.
    pub deviation_nm: f64,
    /// `relativeDeviation` \[1\]: `deviation / max(|referenceTorqueFiltered|,`
    /// [`MIN_REFERENCE_TORQUE_NM`]`)`.
    pub relative_deviation: f64,
    /// `withinTolerance`: `|deviation| ≤ max(tolerance·|referenceTorqueFiltered|,
    /// toleranceAbsolute)` (see [`crate::compare::band_nm`]).
    pub within_tolerance: bool,
    /// `evaluationValid`: the gate of stage 11 holds for this sample and `inputValid` is
    /// true (a sample with a held input is never evaluated).
    pub evaluation_valid: bool,
    /// `inputValid`: every real input of this sample was finite (non-finite ones were
    /// replaced by their last finite value).
    pub input_valid: bool,
}

impl ChainOutputs {
    /// The Real outputs, in the order of the first [`REAL_OUTPUT_COUNT`] [`OUTPUT_NAMES`].
    pub fn real_outputs(&self) -> [f64; REAL_OUTPUT_COUNT] {
        let s = &self.stages;
        [
            s.crankshaft_torque_nm,
            s.wheel_sum_nm,
            s.gearbox_output_nm,
            s.gearbox_input_nm,
            s.converter_efficiency_nm,
            s.oil_pump_nm,
            s.converter_nm,
            s.variants_nm[0],
            s.variants_nm[1],
            s.variants_nm[2],
            s.variants_nm[3],
            self.reference_filtered_nm,
            self.deviation_nm,
            self.relative_deviation,
        ]
    }

    /// The Boolean outputs, in the order of the [`FLAG_OUTPUT_COUNT`] [`OUTPUT_NAMES`] after
    /// the Reals.
    pub fn flag_outputs(&self) -> [bool; FLAG_OUTPUT_COUNT] {
        [
            self.within_tolerance,
            self.evaluation_valid,
            self.stages.table_clamped,
            self.input_valid,
        ]
    }
}

/// Guard of the relative deviation [N·m]: below this reference magnitude the deviation is
/// divided by this value instead.
pub const MIN_REFERENCE_TORQUE_NM: f64 = 1.0;

/// Why the chain cannot run.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ChainError {
    #[error(transparent)]
    Parameter(#[from] ParameterError),
    #[error("filter: {0}")]
    Filter(#[from] FilterError),
    #[error(
        "sample {index}: time {time_s} s does not advance past the previous sample's {previous_s} s"
    )]
    TimeNotAdvancing {
        index: u64,
        time_s: f64,
        previous_s: f64,
    },
    #[error("sample {index}: time is not finite ({time_s})")]
    TimeNotFinite { index: u64, time_s: f64 },
    #[error("nothing to commit: no sample has been evaluated since the last commit")]
    NothingToCommit,
    #[error("the signal is empty")]
    EmptySignal,
}

/// Where the table lookups of the previous sample fell, to start the next sample's searches
/// from ([`compute_stages_from`]). Hints only shorten the searches: the results are the
/// same for any hints.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LookupHints {
    gearbox_loss: CellHints,
    oil_pump_loss: CellHints,
    converter: usize,
    residual: usize,
}

/// Stages 3–10 for one sample (pure).
pub fn compute_stages(params: &ChainParameters, tables: &Tables, x: &StageInputs) -> StageOutputs {
    compute_stages_from(params, tables, x, &mut LookupHints::default())
}

/// [`compute_stages`] with the table searches started from where the previous sample's
/// lookups fell (`hints`, updated for the next sample). Consecutive samples of a signal
/// mostly fall into the same table cells, so a run over a signal carries one
/// [`LookupHints`] from sample to sample; the outputs equal [`compute_stages`]'s bit for bit.
#[inline(always)]
pub fn compute_stages_from(
    params: &ChainParameters,
    tables: &Tables,
    x: &StageInputs,
    hints: &mut LookupHints,
) -> StageOutputs {
    let mut clamped = false;
    let mut loss_table_missing = false;
    let gearbox_output_nm = final_drive::gearbox_output_torque(
        x.wheel_torque_nm,
        params.final_drive_ratio,
        params.final_drive_efficiency,
        params.inertia.output_kgm2,
        x.output_acceleration_rad_s2,
    );
    let Some(ratio) = params.gear_ratio(x.gear) else {
        return unsupported_gear(x, gearbox_output_nm);
    };

    // Stage 4.
    let (gearbox, missing) = gearbox_mesh(params, tables, x, gearbox_output_nm, ratio, hints);
    loss_table_missing |= missing;
    clamped |= gearbox.clamped;
    // Stage 5.
    let gearbox_input_nm = gearbox_inertia::gearbox_input_torque(
        gearbox.torque_nm,
        params.inertia.gearbox_for_gear(x.gear),
        x.turbine_acceleration_rad_s2,
    );
    // Stage 6.
    let speed_ratio = converter::speed_ratio(x.turbine_speed_rad_s, x.engine_speed_rad_s);
    let eff = converter::converter_output_torque_from(
        gearbox_input_nm,
        &tables.converter,
        speed_ratio,
        x.lockup_closed,
        &mut hints.converter,
    );
    clamped |= eff.clamped;
    // Stage 7.
    let (pump, missing) = oil_pump_stage(params, tables, x, eff.value, hints);
    loss_table_missing |= missing;
    clamped |= pump.clamped;
    // Stage 8.
    let converter_nm = converter_inertia::converter_torque(
        pump.torque_nm,
        params.inertia.converter_kgm2,
        x.engine_acceleration_rad_s2,
    );
    // Stage 9 (both ways, for the variants).
    let with_residual = residual::uncompensated_torque_from(
        converter_nm,
        &tables.residual,
        x.engine_speed_rad_s,
        true,
        &mut hints.residual,
    );
    clamped |= with_residual.clamped;
    let residual_nm = with_residual.value - converter_nm;
    // Stage 10 (both ways).
    let j_e = params.inertia.engine_kgm2;
    let a_e = x.engine_acceleration_rad_s2;
    let (variants_nm, chosen) = crankshaft_variants(params, converter_nm, with_residual.value, a_e);
    StageOutputs {
        wheel_sum_nm: x.wheel_torque_nm,
        gearbox_output_nm,
        gearbox_mesh_nm: gearbox.torque_nm,
        gearbox_loss_nm: gearbox.loss_nm,
        gearbox_input_nm,
        speed_ratio,
        converter_efficiency_nm: eff.value,
        oil_pump_loss_nm: pump.loss_nm,
        oil_pump_nm: pump.torque_nm,
        converter_nm,
        residual_nm,
        engine_inertia_nm: j_e * a_e,
        variants_nm,
        crankshaft_torque_nm: variants_nm[chosen],
        gearbox_loss_iterations: gearbox.iterations,
        gearbox_loss_converged: gearbox.converged,
        gearbox_loss_fallback: gearbox.fallback,
        oil_pump_loss_iterations: pump.iterations,
        oil_pump_loss_fallback: pump.fallback,
        table_clamped: clamped || loss_table_missing,
        gear_supported: true,
        loss_table_missing,
    }
}

/// Stage 4: the gearbox input torque before gearbox inertia, the loss table inverted by
/// iteration. A loss table lacking the gear gives the lossless torque (marked clamped) and
/// `true`: the table is missing.
#[inline(always)]
fn gearbox_mesh(
    params: &ChainParameters,
    tables: &Tables,
    x: &StageInputs,
    gearbox_output_nm: f64,
    ratio: f64,
    hints: &mut LookupHints,
) -> (gearbox_loss::Inversion, bool) {
    let mut missing = false;
    let gearbox = gearbox_loss::gearbox_mesh_torque_from(
        gearbox_output_nm,
        ratio,
        &tables.gearbox_loss,
        x.gear,
        x.oil_temperature_k,
        x.turbine_speed_rad_s,
        &params.loss_iteration,
        &mut hints.gearbox_loss,
    )
    .unwrap_or_else(|_| {
        missing = true;
        lossless(gearbox_output_nm / ratio)
    });
    (gearbox, missing)
}

/// Stage 7: the torque after the oil pump loss, the loss table inverted by iteration. A loss
/// table lacking the gear gives the lossless torque (marked clamped) and `true`: the table
/// is missing.
#[inline(always)]
fn oil_pump_stage(
    params: &ChainParameters,
    tables: &Tables,
    x: &StageInputs,
    converter_efficiency_nm: f64,
    hints: &mut LookupHints,
) -> (gearbox_loss::Inversion, bool) {
    let mut missing = false;
    let pump = oil_pump::oil_pump_torque_from(
        converter_efficiency_nm,
        &tables.oil_pump_loss,
        x.gear,
        x.oil_temperature_k,
        x.engine_speed_rad_s,
        &params.loss_iteration,
        &mut hints.oil_pump_loss,
    )
    .unwrap_or_else(|_| {
        missing = true;
        lossless(converter_efficiency_nm)
    });
    (pump, missing)
}

/// The outputs for a gear the parameters have no ratio for: the wheel sum, stage 3 and the
/// speed ratio are known, every torque past stage 3 is NaN and the gear is marked unsupported.
#[inline(always)]
fn unsupported_gear(x: &StageInputs, gearbox_output_nm: f64) -> StageOutputs {
    let nan = f64::NAN;
    StageOutputs {
        wheel_sum_nm: x.wheel_torque_nm,
        gearbox_output_nm,
        gearbox_mesh_nm: nan,
        gearbox_loss_nm: nan,
        gearbox_input_nm: nan,
        speed_ratio: converter::speed_ratio(x.turbine_speed_rad_s, x.engine_speed_rad_s),
        converter_efficiency_nm: nan,
        oil_pump_loss_nm: nan,
        oil_pump_nm: nan,
        converter_nm: nan,
        residual_nm: nan,
        engine_inertia_nm: nan,
        variants_nm: [nan; 4],
        crankshaft_torque_nm: nan,
        gearbox_loss_iterations: 0,
        gearbox_loss_converged: false,
        gearbox_loss_fallback: false,
        oil_pump_loss_iterations: 0,
        oil_pump_loss_fallback: false,
        table_clamped: false,
        gear_supported: false,
        loss_table_missing: false,
    }
}

/// Stage 10 both ways, with and without the residual: the four crankshaft torque variants
/// (\[1\] neither term, \[2\] residual only, \[3\] engine inertia only, \[4\] both) and the
/// index of the one `compensateEngineInertia` and `compensateResidualLoss` choose.
#[inline(always)]
fn crankshaft_variants(
    params: &ChainParameters,
    converter_nm: f64,
    with_residual_nm: f64,
    engine_acceleration_rad_s2: f64,
) -> ([f64; 4], usize) {
    let j_e = params.inertia.engine_kgm2;
    let a_e = engine_acceleration_rad_s2;
    let variants_nm = [
        engine_inertia::crankshaft_torque(converter_nm, j_e, a_e, false),
        engine_inertia::crankshaft_torque(with_residual_nm, j_e, a_e, false),
        engine_inertia::crankshaft_torque(converter_nm, j_e, a_e, true),
        engine_inertia::crankshaft_torque(with_residual_nm, j_e, a_e, true),
    ];
    let chosen = match (
        params.compensate_engine_inertia,
        params.compensate_residual_loss,
    ) {
        (false, false) => 0,
        (false, true) => 1,
        (true, false) => 2,
        (true, true) => 3,
    };
    (variants_nm, chosen)
}

fn lossless(torque_nm: f64) -> gearbox_loss::Inversion {
    gearbox_loss::Inversion {
        torque_nm,
        loss_nm: 0.0,
        iterations: 0,
        converged: false,
        fallback: false,
        clamped: true,
    }
}

/// The comparison of stage 11 for one sample: `(deviation, relative deviation, within)`,
/// within meaning `|deviation| ≤ max(tolerance·|τ_ref|, toleranceAbsolute)`.
pub fn compare(
    params: &ChainParameters,
    crankshaft_nm: f64,
    reference_nm: f64,
) -> (f64, f64, bool) {
    let deviation = crankshaft_nm - reference_nm;
    let relative = deviation / reference_nm.abs().max(MIN_REFERENCE_TORQUE_NM);
    (
        deviation,
        relative,
        deviation.abs() <= params.band_nm(reference_nm),
    )
}

/// The gate of stage 11 for one sample, which also requires every input of the sample to
/// have been finite (`input_valid`): a held value is never evaluated.
fn gate(
    params: &ChainParameters,
    x: &RawSample,
    time_since_gear_change_s: f64,
    input_valid: bool,
) -> bool {
    input_valid
        && crate::compare::is_evaluated(
            x.gear,
            x.lockup_closed,
            x.oil_temperature_k,
            time_since_gear_change_s,
            &params.gate,
        )
}

/// Replaces non-finite real inputs by the last finite ones (`held`, updated in place).
/// Returns whether every input was finite. The time is not touched.
#[inline]
fn hold_inputs(x: &mut RawSample, held: &mut [f64; HELD_INPUTS]) -> bool {
    let values = real_inputs(x);
    // The common case: every input finite, all of them become the held values.
    if all_finite(&values) {
        *held = values;
        return true;
    }
    let mut fields = [
        &mut x.wheel_torque_left_nm,
        &mut x.wheel_torque_right_nm,
        &mut x.engine_speed_rad_s,
        &mut x.turbine_speed_rad_s,
        &mut x.gearbox_output_speed_rad_s,
        &mut x.oil_temperature_k,
        &mut x.reference_torque_nm,
    ];
    let mut valid = true;
    for (field, last) in fields.iter_mut().zip(held.iter_mut()) {
        if field.is_finite() {
            *last = **field;
        } else {
            valid = false;
            **field = *last;
        }
    }
    valid
}

/// Whether every real input [`hold_inputs`] guards is finite (what it returns).
#[inline]
fn inputs_finite(x: &RawSample) -> bool {
    all_finite(&real_inputs(x))
}

/// The real inputs [`hold_inputs`] guards, in the order of its `held` values.
#[inline]
fn real_inputs(x: &RawSample) -> [f64; HELD_INPUTS] {
    [
        x.wheel_torque_left_nm,
        x.wheel_torque_right_nm,
        x.engine_speed_rad_s,
        x.turbine_speed_rad_s,
        x.gearbox_output_speed_rad_s,
        x.oil_temperature_k,
        x.reference_torque_nm,
    ]
}

/// How many signals go through the low-pass filter ([`filter_inputs`]).
const FILTERED: usize = 5;

/// The signals the low-pass filter takes, from a sample whose inputs are held: the wheel
/// torque sum (stage 1), the engine, turbine and gearbox output speeds, and the reference.
#[inline]
fn filter_inputs(wheel: &WheelSensors, x: &RawSample) -> [f64; FILTERED] {
    [
        conditioning::wheel_sum(wheel, x.wheel_torque_left_nm, x.wheel_torque_right_nm),
        x.engine_speed_rad_s,
        x.turbine_speed_rad_s,
        x.gearbox_output_speed_rad_s,
        x.reference_torque_nm,
    ]
}

/// Whether every value is finite, in one sum: `v·0` is ±0 for a finite `v` and NaN for
/// ±∞ and NaN, so the sum of the products is 0 exactly when every value is finite.
#[inline(always)]
fn all_finite<const N: usize>(values: &[f64; N]) -> bool {
    values.iter().fold(0.0, |sum, v| sum + v * 0.0) == 0.0
}

/// Position of the oil temperature among the inputs [`hold_inputs`] guards.
const OIL_TEMPERATURE: usize = 5;

/// Number of real inputs [`hold_inputs`] guards.
const HELD_INPUTS: usize = 7;

/// What is held before any finite value has been seen: 0 for torques and speeds, 20 °C
/// (293.15 K) for the oil temperature.
const INITIAL_HELD: [f64; HELD_INPUTS] = [0.0, 0.0, 0.0, 0.0, 0.0, 293.15, 0.0];

#[cfg(test)]
mod tests;
