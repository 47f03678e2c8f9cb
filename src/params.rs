//! Parameters of the compensation chain: the vehicle data and the method's settings.
//!
//! Every field maps one-to-one to a parameter of `CrankshaftTorqueDVM.fmu` (`docs/interface.md`); the
//! FMU name is given on each field. Units are SI and are in the field names.
//! [`ChainParameters::default`] is the demo vehicle.

/// Number of forward gears the parameter set holds ratios for.
pub const GEAR_COUNT: usize = 8;

/// Stage 0: wheel torque sensor conditioning, `τ_cal = g·(τ_raw − o)`, `τ_w = s_L·τ_L + s_R·τ_R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSensors {
    /// `wheelSign.left` (+1 by default).
    pub sign_left: f64,
    /// `wheelSign.right` (−1 by default: the thesis's Eq. 8, `T_l − T_r`).
    pub sign_right: f64,
    /// `wheelGain.left` \[1\].
    pub gain_left: f64,
    /// `wheelGain.right` \[1\].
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
    /// `filter.cutoffFrequency` \[Hz\] (default 1 Hz: the thesis's normalized 0.02 at 100 Hz).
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
    /// `gate.minOilTemperature` \[K\] (default 343.15 K = 70 °C).
    pub min_oil_temperature_k: f64,
    /// Samples within this time after a gear change are not evaluated \[s\] (default 0.5).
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
    /// Gearbox inertia per forward gear [kg·m²] (index 0 = 1st), referred to the input shaft;
    /// when set it replaces `gearbox_kgm2` for gears 1…8 (stage 5, "optionally per
    /// gear"). Not an FMU parameter.
    pub gearbox_per_gear_kgm2: Option<[f64; GEAR_COUNT]>,
    /// `inertia.converter` [kg·m²].
    pub converter_kgm2: f64,
    /// `inertia.engine` [kg·m²]: engine and flexplate.
    pub engine_kgm2: f64,
}

impl Default for Inertias {
    fn default() -> Self {
        // Demo vehicle. The wheel torque sensors sit on the wheel hubs, so the wheel
        // and tyre inertias are on the road side of them; what lies between the gearbox output
        // and the sensors is the final drive and differential with the half-shafts, 0.05 kg·m²
        // referred to the gearbox output shaft. (The thesis's case, `J_final + J_wheel`, is
        // this field set to include both wheels: + 2·0.78 / i_fd².)
        Self {
            output_kgm2: 0.05,
            gearbox_kgm2: 0.035,
            gearbox_per_gear_kgm2: None,
            converter_kgm2: 0.12,
            engine_kgm2: 0.18,
        }
    }
}

impl Inertias {
    /// The gearbox inertia for `gear`: the per-gear value when given (forward gears), else
    /// `gearbox_kgm2`.
    pub fn gearbox_for_gear(&self, gear: i32) -> f64 {
        match self.gearbox_per_gear_kgm2 {
            Some(per_gear) if gear >= 1 && (gear as usize) <= GEAR_COUNT => {
                per_gear[gear as usize - 1]
            }
            _ => self.gearbox_kgm2,
        }
    }
}

/// All parameters of the compensation chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainParameters {
    pub wheel: WheelSensors,
    /// `finalDriveRatio` \[1\] (> 0).
    pub final_drive_ratio: f64,
    /// `finalDriveEfficiency` \[1\] (0 < η ≤ 1).
    pub final_drive_efficiency: f64,
    /// `gearRatio[1..8]` \[1\] (> 0); index 0 is 1st gear.
    pub gear_ratios: [f64; GEAR_COUNT],
    pub inertia: Inertias,
    pub filter: FilterSpec,
    pub loss_iteration: LossIteration,
    /// `tolerance` \[1\]: the relative band (default 0.05 = ±5 %).
    pub tolerance: f64,
    /// `toleranceAbsolute` [N·m]: the smallest half-width of the band (default 5 N·m): a
    /// sample or plateau is judged against `max(tolerance·|τ_ref|, toleranceAbsolute)`, so
    /// that at low torque the band is not narrower than the method's own uncertainty (residual
    /// loss, spin losses of a few N·m).
    pub tolerance_absolute_nm: f64,
    /// `referenceDelay` \[s\]: delay applied to the filtered reference before comparison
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
            tolerance_absolute_nm: 5.0,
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

/// A parameter value the chain cannot run with. `name` is the FMU parameter name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter {name} = {value}: expected {expected}")]
pub struct ParameterError {
    /// The FMU parameter name (`docs/interface.md`), e.g. `gearRatio[3]`.
    pub name: String,
    /// The offending value as given.
    pub value: String,
    /// What the value must be.
    pub expected: String,
}

/// A number with sensible precision for a message: up to 6 significant digits, in
/// scientific notation when very large or small (never the 300 digits of `1e300`).
pub fn format_number(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() {
        format!("{x}")
    } else if !(1e-4..1e6).contains(&a) {
        format!("{x:.4e}")
    } else {
        let digits = (5 - a.log10().floor() as i32).max(0) as usize;
        let text = format!("{x:.digits$}");
        if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            text
        }
    }
}

fn check(
    ok: bool,
    name: &str,
    value: impl std::fmt::Display,
    expected: &str,
) -> Result<(), ParameterError> {
    if ok {
        Ok(())
    } else {
        Err(ParameterError {
            name: name.to_string(),
            value: value.to_string(),
            expected: expected.to_string(),
        })
    }
}

const POSITIVE: &str = "a positive finite number";

/// The most iterations `lossIteration.maxIterations` may ask for.
pub const MAX_LOSS_ITERATIONS: u32 = 1000;

/// What `gate.gear` may be: a forward gear `1…GEAR_COUNT`, or `−1` (reverse).
pub fn is_gate_gear(gear: i64) -> bool {
    gear == -1 || (1..=GEAR_COUNT as i64).contains(&gear)
}
const NON_NEGATIVE: &str = "a finite number ≥ 0";
const FINITE: &str = "a finite number";

impl ChainParameters {
    /// Checks every parameter that does not depend on the sample interval; the first bad
    /// one is reported by its FMU name. The one rule for the FMU and the command line (whose
    /// `vehicle.toml` checks use the same limits). See [`ChainParameters::validate_step`] for
    /// the offline chain's cutoff against the Nyquist frequency (the causal chain clamps it
    /// instead, [`crate::signal::step_filter`]).
    pub fn validate(&self) -> Result<(), ParameterError> {
        let w = &self.wheel;
        for (name, v) in [
            ("wheelSign.left", w.sign_left),
            ("wheelSign.right", w.sign_right),
            ("wheelGain.left", w.gain_left),
            ("wheelGain.right", w.gain_right),
            ("wheelOffset.left", w.offset_left_nm),
            ("wheelOffset.right", w.offset_right_nm),
            ("gate.minOilTemperature", self.gate.min_oil_temperature_k),
        ] {
            check(v.is_finite(), name, format_number(v), FINITE)?;
        }
        let r = self.final_drive_ratio;
        check(
            r.is_finite() && r > 0.0,
            "finalDriveRatio",
            format_number(r),
            POSITIVE,
        )?;
        let e = self.final_drive_efficiency;
        check(
            e > 0.0 && e <= 1.0,
            "finalDriveEfficiency",
            format_number(e),
            "a number in (0, 1]",
        )?;
        for (i, &g) in self.gear_ratios.iter().enumerate() {
            if !(g.is_finite() && g > 0.0) {
                check(
                    false,
                    &format!("gearRatio[{}]", i + 1),
                    format_number(g),
                    POSITIVE,
                )?;
            }
        }
        let j = &self.inertia;
        for (name, v) in [
            ("inertia.output", j.output_kgm2),
            ("inertia.gearbox", j.gearbox_kgm2),
            ("inertia.converter", j.converter_kgm2),
            ("inertia.engine", j.engine_kgm2),
            ("referenceDelay", self.reference_delay_s),
            ("toleranceAbsolute", self.tolerance_absolute_nm),
            ("gate.settleAfterShift", self.gate.settle_after_shift_s),
        ] {
            check(
                v.is_finite() && v >= 0.0,
                name,
                format_number(v),
                NON_NEGATIVE,
            )?;
        }
        if let Some(per_gear) = &j.gearbox_per_gear_kgm2 {
            for (i, &v) in per_gear.iter().enumerate() {
                let name = format!("inertia.gearbox[{}]", i + 1);
                check(
                    v.is_finite() && v >= 0.0,
                    &name,
                    format_number(v),
                    NON_NEGATIVE,
                )?;
            }
        }
        check(
            self.filter.order >= 1,
            "filter.order",
            self.filter.order,
            "an integer ≥ 1",
        )?;
        let fc = self.filter.cutoff_hz;
        check(
            fc.is_finite() && fc > 0.0,
            "filter.cutoffFrequency",
            format_number(fc),
            POSITIVE,
        )?;
        let it = &self.loss_iteration;
        check(
            (1..=MAX_LOSS_ITERATIONS).contains(&it.max_iterations),
            "lossIteration.maxIterations",
            it.max_iterations,
            &format!("an integer 1 to {MAX_LOSS_ITERATIONS}"),
        )?;
        let tol = it.tolerance_nm;
        check(
            tol.is_finite() && tol > 0.0,
            "lossIteration.tolerance",
            format_number(tol),
            POSITIVE,
        )?;
        check(
            self.tolerance.is_finite() && self.tolerance > 0.0,
            "tolerance",
            format_number(self.tolerance),
            POSITIVE,
        )?;
        check(
            is_gate_gear(i64::from(self.gate.gear)),
            "gate.gear",
            self.gate.gear,
            &format!("a forward gear 1 to {GEAR_COUNT} or -1 (reverse)"),
        )?;
        Ok(())
    }

    /// The half-width of the comparison band at the reference torque `reference_nm` [N·m]:
    /// `max(tolerance·|τ_ref|, toleranceAbsolute)`.
    pub fn band_nm(&self, reference_nm: f64) -> f64 {
        crate::compare::band_nm(self.tolerance, self.tolerance_absolute_nm, reference_nm)
    }

    /// Checks that the filter can run at the sample interval `step_s`: the cutoff must lie
    /// below the Nyquist frequency `1/(2·step_s)`.
    pub fn validate_step(&self, step_s: f64) -> Result<(), ParameterError> {
        let fc = self.filter.cutoff_hz;
        let nyquist = 0.5 / step_s;
        if step_s.is_finite() && step_s > 0.0 && fc < nyquist {
            // The passing path builds no text: it runs in every FMU step.
            return Ok(());
        }
        check(
            false,
            "filter.cutoffFrequency",
            format_number(fc),
            &format!(
                "below the Nyquist frequency {} Hz of the step {} s",
                format_number(nyquist),
                format_number(step_s)
            ),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        assert_eq!(ChainParameters::default().validate(), Ok(()));
        assert_eq!(ChainParameters::default().validate_step(0.01), Ok(()));
    }

    #[test]
    fn numbers_in_messages_have_sensible_precision() {
        assert_eq!(format_number(0.01), "0.01");
        assert_eq!(format_number(87.123456789), "87.1235");
        assert_eq!(format_number(30.7), "30.7");
        assert_eq!(format_number(1e300), "1.0000e300");
        assert_eq!(format_number(-2.5e-7), "-2.5000e-7");
        assert_eq!(format_number(0.0), "0");
        assert_eq!(format_number(123456.0), "123456");
        assert_eq!(format_number(f64::NAN), "NaN");
        let p = ChainParameters {
            final_drive_ratio: -1e300,
            ..Default::default()
        };
        assert_eq!(
            p.validate().unwrap_err().to_string(),
            "parameter finalDriveRatio = -1.0000e300: expected a positive finite number"
        );
    }

    #[test]
    fn gearbox_inertia_per_gear() {
        let mut j = Inertias::default();
        assert_eq!(j.gearbox_for_gear(3), 0.035);
        j.gearbox_per_gear_kgm2 = Some([0.05, 0.045, 0.04, 0.038, 0.036, 0.035, 0.033, 0.031]);
        assert_eq!(j.gearbox_for_gear(3), 0.04);
        assert_eq!(j.gearbox_for_gear(-1), 0.035);
        assert_eq!(j.gearbox_for_gear(0), 0.035);
    }

    #[test]
    fn bad_parameters_are_named() {
        let mut p = ChainParameters::default();
        p.gear_ratios[2] = -1.95;
        let e = p.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter gearRatio[3] = -1.95: expected a positive finite number"
        );
        let p = ChainParameters {
            final_drive_efficiency: 1.2,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "finalDriveEfficiency");
        let p = ChainParameters {
            final_drive_ratio: 0.0,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "finalDriveRatio");
        let p = ChainParameters {
            filter: FilterSpec {
                order: 0,
                cutoff_hz: 1.0,
            },
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().name, "filter.order");
        // 60 Hz cutoff at a 0.01 s step: Nyquist is 50 Hz.
        let p = ChainParameters {
            filter: FilterSpec {
                order: 2,
                cutoff_hz: 60.0,
            },
            ..Default::default()
        };
        assert_eq!(p.validate(), Ok(()));
        let e = p.validate_step(0.01).unwrap_err();
        let mut q = ChainParameters::default();
        q.inertia.gearbox_per_gear_kgm2 = Some([0.04, 0.04, -0.03, 0.03, 0.03, 0.03, 0.03, 0.03]);
        assert_eq!(q.validate().unwrap_err().name, "inertia.gearbox[3]");
        assert_eq!(e.name, "filter.cutoffFrequency");
        assert!(e.to_string().contains("Nyquist frequency 50 Hz"), "{e}");
    }

    #[test]
    fn gate_gear_and_iteration_limits_are_those_of_the_command_line() {
        for gear in [-1, 1, 3, 8] {
            let mut p = ChainParameters::default();
            p.gate.gear = gear;
            assert_eq!(p.validate(), Ok(()), "gear {gear}");
        }
        for gear in [0, 9, 99, -5, i32::MIN] {
            let mut p = ChainParameters::default();
            p.gate.gear = gear;
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, "gate.gear");
            assert_eq!(e.value, gear.to_string());
            assert!(e.expected.contains("1 to 8 or -1"), "{e}");
        }
        for (n, ok) in [
            (1, true),
            (1000, true),
            (0, false),
            (1001, false),
            (u32::MAX, false),
        ] {
            let mut p = ChainParameters::default();
            p.loss_iteration.max_iterations = n;
            match p.validate() {
                Ok(()) => assert!(ok, "{n}"),
                Err(e) => {
                    assert!(!ok, "{n}: {e}");
                    assert_eq!(e.name, "lossIteration.maxIterations");
                    assert_eq!(
                        e.to_string(),
                        format!(
                            "parameter lossIteration.maxIterations = {n}: expected an integer 1 to 1000"
                        )
                    );
                }
            }
        }
    }
}
