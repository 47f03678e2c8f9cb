//! Parameters of the compensation chain: the vehicle data and the method's settings.
//!
//! Every field maps one-to-one to a parameter of `CrankshaftTorqueDVM.fmu` (spec §5); the
//! FMU name is given on each field. Units are SI and are in the field names.
//! [`ChainParameters::default`] is the demo vehicle (spec §6).

/// Number of forward gears the parameter set holds ratios for.
pub const GEAR_COUNT: usize = 8;

/// Stage 0: wheel torque sensor conditioning, `τ_cal = g·(τ_raw − o)`, `τ_w = s_L·τ_L + s_R·τ_R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSensors {
    /// `wheelSign.left` (+1 by default).
    pub sign_left: f64,
    /// `wheelSign.right` (−1 by default: the thesis's Eq. 8, `T_l − T_r`).
    pub sign_right: f64,
    /// `wheelGain.left` [1].
    pub gain_left: f64,
    /// `wheelGain.right` [1].
    pub gain_right: f64,
    /// `wheelOffset.left` [N·m], subtracted from the raw signal before the gain.
    pub offset_left_nm: f64,
    /// `wheelOffset.right` [N·m].
    pub offset_right_nm: f64,
}

impl Default for WheelSensors {
    fn default() -> Self {
        Self {
            sign_left: 1.0,
            sign_right: -1.0,
            gain_left: 1.0,
            gain_right: 1.0,
            offset_left_nm: 0.0,
            offset_right_nm: 0.0,
        }
    }
}

/// Stage 1: the Butterworth low-pass applied to the wheel torque sum, the three speeds and
/// the reference torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterSpec {
    /// `filter.order` (default 2).
    pub order: usize,
    /// `filter.cutoffFrequency` [Hz] (default 1 Hz: the thesis's normalized 0.02 at 100 Hz).
    pub cutoff_hz: f64,
}

impl Default for FilterSpec {
    fn default() -> Self {
        Self {
            order: 2,
            cutoff_hz: 1.0,
        }
    }
}

/// Stages 4 and 7: fixed-point inversion of a loss table indexed by input torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossIteration {
    /// `lossIteration.maxIterations` (default 5).
    pub max_iterations: u32,
    /// `lossIteration.tolerance` [N·m] (default 0.1).
    pub tolerance_nm: f64,
}

impl Default for LossIteration {
    fn default() -> Self {
        Self {
            max_iterations: 5,
            tolerance_nm: 0.1,
        }
    }
}

/// Stage 11: which samples are evaluated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// `gate.gear`: the evaluated gear (default 3).
    pub gear: i32,
    /// `gate.minOilTemperature` [K] (default 343.15 K = 70 °C).
    pub min_oil_temperature_k: f64,
    /// Samples within this time after a gear change are not evaluated [s] (default 0.5).
    pub settle_after_shift_s: f64,
    /// Lock-up clutch must be closed (default true).
    pub require_lockup_closed: bool,
}

impl Default for Gate {
    fn default() -> Self {
        Self {
            gear: 3,
            min_oil_temperature_k: 343.15,
            settle_after_shift_s: 0.5,
            require_lockup_closed: true,
        }
    }
}

/// The inertias of the chain, each referred to the shaft whose acceleration multiplies it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertias {
    /// `inertia.output` [kg·m²]: between gearbox output and sensors, referred to the gearbox
    /// output shaft (final drive + both wheels).
    pub output_kgm2: f64,
    /// `inertia.gearbox` [kg·m²]: gearbox, referred to its input shaft.
    pub gearbox_kgm2: f64,
    /// `inertia.converter` [kg·m²].
    pub converter_kgm2: f64,
    /// `inertia.engine` [kg·m²]: engine and flexplate.
    pub engine_kgm2: f64,
}

impl Default for Inertias {
    fn default() -> Self {
        // Demo vehicle (spec §6). The wheel torque sensors sit on the wheel hubs, so the wheel
        // and tyre inertias are on the road side of them; what lies between the gearbox output
        // and the sensors is the final drive and differential with the half-shafts, 0.05 kg·m²
        // referred to the gearbox output shaft. (The thesis's case, `J_final + J_wheel`, is
        // this field set to include both wheels: + 2·0.78 / i_fd².)
        Self {
            output_kgm2: 0.05,
            gearbox_kgm2: 0.035,
            converter_kgm2: 0.12,
            engine_kgm2: 0.18,
        }
    }
}

/// All parameters of the compensation chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainParameters {
    pub wheel: WheelSensors,
    /// `finalDriveRatio` [1] (> 0).
    pub final_drive_ratio: f64,
    /// `finalDriveEfficiency` [1] (0 < η ≤ 1).
    pub final_drive_efficiency: f64,
    /// `gearRatio[1..8]` [1] (> 0); index 0 is 1st gear.
    pub gear_ratios: [f64; GEAR_COUNT],
    pub inertia: Inertias,
    pub filter: FilterSpec,
    pub loss_iteration: LossIteration,
    /// `tolerance` [1]: the relative band (default 0.05 = ±5 %).
    pub tolerance: f64,
    /// `referenceDelay` [s]: delay applied to the filtered reference before comparison
    /// (online only; offline the delay is estimated).
    pub reference_delay_s: f64,
    pub gate: Gate,
    /// `compensateEngineInertia`: stage 10 on for `crankshaftTorque`.
    pub compensate_engine_inertia: bool,
    /// `compensateResidualLoss`: stage 9 on for `crankshaftTorque`.
    pub compensate_residual_loss: bool,
}

impl Default for ChainParameters {
    fn default() -> Self {
        Self {
            wheel: WheelSensors::default(),
            final_drive_ratio: 3.075,
            final_drive_efficiency: 0.97,
            gear_ratios: [5.250, 3.029, 1.950, 1.457, 1.221, 1.000, 0.809, 0.673],
            inertia: Inertias::default(),
            filter: FilterSpec::default(),
            loss_iteration: LossIteration::default(),
            tolerance: 0.05,
            reference_delay_s: 0.0,
            gate: Gate::default(),
            compensate_engine_inertia: true,
            compensate_residual_loss: true,
        }
    }
}

impl ChainParameters {
    /// The ratio of `gear` (1-based forward gears; reverse −1 uses 1st gear's ratio with the
    /// sign of the speeds handling direction). `None` for neutral or a gear without a ratio.
    pub fn gear_ratio(&self, gear: i32) -> Option<f64> {
        match gear {
            g if g >= 1 && (g as usize) <= GEAR_COUNT => Some(self.gear_ratios[g as usize - 1]),
            -1 => Some(self.gear_ratios[0]),
            _ => None,
        }
    }
}
