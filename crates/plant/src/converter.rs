//! The hydrodynamic torque converter (lock-up clutch open): pump and turbine torques from the
//! two speeds.
//!
//! The model is the steady-state characteristic a converter data sheet gives (SAE J643
//! terms): the capacity or K-factor `K(SR) = ω_p/√τ_p` and the torque ratio
//! `TR(SR) = τ_t/τ_p` over the speed ratio `SR = ω_t/ω_p`.
//!
//! # Drive (0 ≤ ω_t ≤ ω_p, the pump drives)
//!
//! `τ_p = λ(SR)·ω_p²`, `λ = 1/K² = λ₀·(1 − SRⁿ)`, `τ_t = TR(SR)·τ_p`, with
//!
//! - `K₀ = K(0)` = 12.5 rad/s/√(N·m) = 119.4 rpm/√(N·m): a 350 N·m stall at 233.9 rad/s
//!   (2233 rpm), a converter matched to a 2.0 L turbo engine;
//! - n = 5: K nearly flat to SR 0.5 (×1.02), ×1.22 at 0.8, ×1.56 at 0.9, and K → ∞ at SR = 1,
//!   where the converter transmits no torque (chosen to the shape of published K-factor
//!   curves);
//! - `TR(SR) = 1 + (TR₀ − 1)·(1 − SR/SR_c)^p` below the coupling point `SR_c` = 0.87 and 1
//!   above it (the stator freewheels), stall ratio TR₀ = 2.15, p = 1.15 (chosen so that the
//!   curve is nearly straight, as measured ones are, and C¹ at the coupling point). The
//!   efficiency `TR·SR` rises to 0.87 at the coupling point and then with SR towards 1, below
//!   1 everywhere, so the converter dissipates `τ_p·ω_p·(1 − TR·SR) ≥ 0`.
//!
//! # Overrun (ω_t > ω_p ≥ 0, the turbine drives)
//!
//! A fluid coupling driven from the turbine: `τ_t = τ_p = −λ_o(SR')·ω_t²` with `SR' = ω_p/ω_t
//! = 1/SR` and `λ_o = a·λ₀·(1 − SR'^m)`. The overrun capacity is a = 0.6 of the drive capacity
//! (the blades are shaped for drive; chosen), and `m = n/a` makes both torques C¹ through
//! SR = 1 (their slopes there, `n·λ₀·ω` and `m·a·λ₀·ω`, agree).
//!
//! # Outside the normal quadrant (finite and dissipative, for robustness)
//!
//! - `ω_t < 0 ≤ ω_p` (the car rolls back against the engine): the stall characteristic plus
//!   the overrun one of the reversed turbine, `τ_p = λ₀ω_p² + aλ₀ω_t²`,
//!   `τ_t = TR₀λ₀ω_p² + aλ₀ω_t²`; both members absorb power;
//! - `ω_p < 0`: the mirror image, `τ(ω_p, ω_t) = −τ(−ω_p, −ω_t)`.
//!
//! The torques are continuous everywhere (also across ω_t = 0 and ω_p = 0) and 0 when both
//! speeds are 0.

use crate::math::pow;
use crate::{PlantError, check};

/// The converter's characteristic (Default = the demo car; module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConverterParams {
    /// Capacity factor at stall, K(0) [rad/s/√(N·m)].
    pub stall_k_factor: f64,
    /// Exponent n of the capacity's fall to 0 at SR = 1.
    pub capacity_exponent: f64,
    /// Torque ratio at stall, TR(0).
    pub stall_torque_ratio: f64,
    /// Coupling point: TR = 1 from this speed ratio on.
    pub coupling_speed_ratio: f64,
    /// Exponent p of the torque ratio's approach to 1 (> 1 for a C¹ coupling point).
    pub torque_ratio_exponent: f64,
    /// Overrun capacity over drive capacity, a.
    pub overrun_capacity_ratio: f64,
}

impl Default for ConverterParams {
    fn default() -> Self {
        Self {
            stall_k_factor: 12.5,
            capacity_exponent: 5.0,
            stall_torque_ratio: 2.15,
            coupling_speed_ratio: 0.87,
            torque_ratio_exponent: 1.15,
            overrun_capacity_ratio: 0.6,
        }
    }
}

impl ConverterParams {
    /// Checks every parameter (the dissipation needs `TR·SR ≤ 1`, which holds for a stall
    /// ratio up to 3 with the coupling point below 1).
    pub fn validate(&self) -> Result<(), PlantError> {
        check("stall_k_factor", self.stall_k_factor, "> 0", |v| v > 0.0)?;
        check("capacity_exponent", self.capacity_exponent, "≥ 1", |v| {
            v >= 1.0
        })?;
        check(
            "stall_torque_ratio",
            self.stall_torque_ratio,
            "1 ≤ TR₀ ≤ 3",
            |v| (1.0..=3.0).contains(&v),
        )?;
        check(
            "coupling_speed_ratio",
            self.coupling_speed_ratio,
            "0 < SR_c < 1",
            |v| v > 0.0 && v < 1.0,
        )?;
        check(
            "torque_ratio_exponent",
            self.torque_ratio_exponent,
            "1 < p ≤ 2",
            |v| v > 1.0 && v <= 2.0,
        )?;
        check(
            "overrun_capacity_ratio",
            self.overrun_capacity_ratio,
            "0 < a ≤ 1",
            |v| v > 0.0 && v <= 1.0,
        )
    }

    /// λ₀ = 1/K₀² [N·m·s²/rad²].
    fn stall_capacity(&self) -> f64 {
        self.stall_k_factor.powi(-2)
    }

    /// The overrun exponent m = n/a that makes the torques C¹ through SR = 1.
    fn overrun_exponent(&self) -> f64 {
        self.capacity_exponent / self.overrun_capacity_ratio
    }

    /// Drive capacity λ(SR) = λ₀·(1 − SRⁿ) for SR in [0, 1] (λ₀ below 0, 0 above 1).
    fn drive_capacity(&self, speed_ratio: f64) -> f64 {
        let sr = speed_ratio.clamp(0.0, 1.0);
        self.stall_capacity() * (1.0 - pow(sr, self.capacity_exponent))
    }

    /// Overrun capacity λ_o(SR') = a·λ₀·(1 − SR'^m) for SR' = ω_p/ω_t in [0, 1].
    fn overrun_capacity(&self, inverse_speed_ratio: f64) -> f64 {
        let sr = inverse_speed_ratio.clamp(0.0, 1.0);
        self.overrun_capacity_ratio
            * self.stall_capacity()
            * (1.0 - pow(sr, self.overrun_exponent()))
    }

    /// Hydraulic torques (pump torque τ_p, turbine torque τ_t) [N·m] at pump speed ω_p and
    /// turbine speed ω_t (module doc): τ_p is what the converter takes from the engine, τ_t
    /// what it gives the gearbox. Continuous, 0 at SR = 1 and when both speeds are 0,
    /// dissipation `τ_p·ω_p − τ_t·ω_t ≥ 0` for all speeds.
    pub fn torques_nm(&self, pump_speed_rad_s: f64, turbine_speed_rad_s: f64) -> (f64, f64) {
        if pump_speed_rad_s < 0.0 {
            let (pump, turbine) = self.forward_torques_nm(-pump_speed_rad_s, -turbine_speed_rad_s);
            return (-pump, -turbine);
        }
        self.forward_torques_nm(pump_speed_rad_s, turbine_speed_rad_s)
    }

    /// [`ConverterParams::torques_nm`] for ω_p ≥ 0.
    fn forward_torques_nm(&self, pump_speed_rad_s: f64, turbine_speed_rad_s: f64) -> (f64, f64) {
        let (wp, wt) = (pump_speed_rad_s, turbine_speed_rad_s);
        if wt < 0.0 {
            let stall = self.stall_capacity() * wp * wp;
            let reversed = self.overrun_capacity(0.0) * wt * wt;
            return (stall + reversed, self.stall_torque_ratio * stall + reversed);
        }
        if wt <= wp {
            if wp == 0.0 {
                return (0.0, 0.0);
            }
            let sr = wt / wp;
            let pump = self.drive_capacity(sr) * wp * wp;
            return (pump, self.torque_ratio(sr) * pump);
        }
        let torque = -self.overrun_capacity(wp / wt) * wt * wt;
        (torque, torque)
    }

    /// The K-factor [rad/s/√(N·m)] at a speed ratio: in drive (SR < 1) `ω_p/√τ_p =
    /// K₀/√(1 − SRⁿ)`, K₀ for SR ≤ 0; in overrun (SR > 1) the turbine-referred `ω_t/√|τ_t|`
    /// at SR' = 1/SR; infinite at SR = 1. Multiply by 30/π for rpm/√(N·m).
    pub fn k_factor(&self, speed_ratio: f64) -> f64 {
        let capacity = if speed_ratio <= 1.0 {
            self.drive_capacity(speed_ratio)
        } else {
            self.overrun_capacity(1.0 / speed_ratio)
        };
        1.0 / capacity.sqrt()
    }

    /// The torque ratio TR(SR) = τ_t/τ_p: TR₀ for SR ≤ 0, falling to 1 at the coupling
    /// point, 1 from there on (overrun included).
    pub fn torque_ratio(&self, speed_ratio: f64) -> f64 {
        let x = (speed_ratio / self.coupling_speed_ratio).clamp(0.0, 1.0);
        1.0 + (self.stall_torque_ratio - 1.0) * pow(1.0 - x, self.torque_ratio_exponent)
    }

    /// The pump speed [rad/s] at which the converter holds a pump torque at stall (ω_t = 0):
    /// `K₀·√τ`.
    pub fn stall_speed_rad_s(&self, pump_torque_nm: f64) -> f64 {
        self.stall_k_factor * pump_torque_nm.abs().sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{rad_s_to_rpm, rpm_to_rad_s};

    fn close(actual: f64, expected: f64, tolerance: f64) {
        assert!(
            (actual - expected).abs() <= tolerance,
            "expected {expected} ± {tolerance}, got {actual}"
        );
    }

    #[test]
    fn stall_runs_at_the_k_factor_speed() {
        let c = ConverterParams::default();
        c.validate().unwrap();
        // 12.5·√350 = 233.85 rad/s = 2233.1 rpm; at that speed the pump takes 350 N·m and the
        // turbine gives 2.15·350 = 752.5 N·m.
        let w = c.stall_speed_rad_s(350.0);
        close(w, 233.8536, 1e-4);
        close(rad_s_to_rpm(w), 2233.1, 0.1);
        let (pump, turbine) = c.torques_nm(w, 0.0);
        close(pump, 350.0, 1e-9);
        close(turbine, 752.5, 1e-9);
        // 119.4 rpm/√(N·m).
        close(rad_s_to_rpm(c.k_factor(0.0)), 119.366, 1e-3);
    }

    #[test]
    fn hand_values_in_drive_and_overrun() {
        let c = ConverterParams::default();
        // SR = 0.5 at 2000 rpm: λ = (1 − 1/32)/156.25 = 0.0062, τ_p = 0.0062·209.44² = 271.962;
        // TR = 1 + 1.15·(1 − 0.5/0.87)^1.15 = 1.430212.
        let wp = rpm_to_rad_s(2000.0);
        close(c.torque_ratio(0.5), 1.430212, 1e-6);
        let (pump, turbine) = c.torques_nm(wp, 0.5 * wp);
        close(pump, 271.9624, 1e-3);
        close(turbine, 271.9624 * 1.430212, 1e-3);
        // Coupling range: TR = 1.
        assert_eq!(c.torque_ratio(0.9), 1.0);
        // Overrun, ω_t = 2000 rpm, ω_p = 1000 rpm: m = 8.3333, 0.5^m = 0.0031004,
        // τ = −0.6·(1 − 0.0031004)/156.25·209.44² = −167.919.
        let (pump, turbine) = c.torques_nm(0.5 * wp, wp);
        close(pump, -167.919, 1e-3);
        assert_eq!(pump, turbine);
        assert_eq!(c.torques_nm(0.0, 0.0), (0.0, 0.0));
        assert_eq!(c.torques_nm(300.0, 300.0), (0.0, 0.0));
        assert!(c.k_factor(1.0).is_infinite());
        close(c.k_factor(0.8), 12.5 / (1.0 - 0.8f64.powi(5)).sqrt(), 1e-12);
    }

    #[test]
    fn continuous_and_c1_through_the_coupling_point() {
        let c = ConverterParams::default();
        let wp = 200.0;
        let h = 1e-4;
        for which in [0, 1] {
            let f = |wt: f64| {
                let (p, t) = c.torques_nm(wp, wt);
                if which == 0 { p } else { t }
            };
            // Both sides tend to 0; the one-sided slopes agree (−n·λ₀·ω_p = −6.4 N·m·s/rad).
            assert!(f(wp - h).abs() < 1e-3 && f(wp + h).abs() < 1e-3);
            let below = (f(wp) - f(wp - h)) / h;
            let above = (f(wp + h) - f(wp)) / h;
            close(below, -5.0 * wp / 156.25, 1e-2);
            close(above, below, 1e-2);
        }
    }

    #[test]
    fn continuous_across_the_quadrant_borders() {
        let c = ConverterParams::default();
        let h = 1e-9;
        for w in [1.0, 50.0, 400.0] {
            for (a, b) in [
                ((w, h), (w, -h)),
                ((w, -h), (w, h)),
                ((h, w), (-h, w)),
                ((h, -w), (-h, -w)),
                ((-w, h), (-w, -h)),
            ] {
                let (pa, ta) = c.torques_nm(a.0, a.1);
                let (pb, tb) = c.torques_nm(b.0, b.1);
                let scale = 1.0 + pa.abs();
                assert!((pa - pb).abs() < 1e-6 * scale, "{a:?} {b:?}: {pa} {pb}");
                assert!((ta - tb).abs() < 1e-6 * scale, "{a:?} {b:?}: {ta} {tb}");
            }
        }
    }

    #[test]
    fn dissipation_is_never_negative() {
        let c = ConverterParams::default();
        let mut worst = f64::INFINITY;
        for i in -60..=60 {
            for j in -60..=60 {
                let wp = 12.5 * f64::from(i);
                let wt = 12.5 * f64::from(j) + 0.37;
                let (pump, turbine) = c.torques_nm(wp, wt);
                assert!(pump.is_finite() && turbine.is_finite(), "{wp} {wt}");
                let dissipated = pump * wp - turbine * wt;
                assert!(
                    dissipated >= -1e-9 * (1.0 + pump.abs() * wp.abs()),
                    "{wp} {wt}"
                );
                worst = worst.min(dissipated);
            }
        }
        assert!(worst >= -1e-6, "{worst}");
        // The efficiency τ_t·ω_t/(τ_p·ω_p) = TR·SR is below 1 and rises with SR: 0.87 at the
        // coupling point, SR itself above it.
        let mut previous = 0.0;
        for k in 1..100 {
            let sr = f64::from(k) / 100.0;
            let efficiency = sr * c.torque_ratio(sr);
            assert!(
                efficiency < 1.0 && efficiency > previous,
                "{sr}: {efficiency}"
            );
            previous = efficiency;
        }
        close(0.87 * c.torque_ratio(0.87), 0.87, 1e-12);
    }

    #[test]
    fn torque_ratio_is_monotone_and_in_the_typical_range() {
        let c = ConverterParams::default();
        assert!((2.0..=2.3).contains(&c.torque_ratio(0.0)));
        assert_eq!(c.torque_ratio(-0.5), c.torque_ratio(0.0));
        let mut previous = f64::INFINITY;
        for k in 0..=100 {
            let tr = c.torque_ratio(f64::from(k) / 100.0);
            assert!(tr <= previous && tr >= 1.0);
            previous = tr;
        }
        let mut previous = 0.0;
        for k in 0..100 {
            let k_factor = c.k_factor(f64::from(k) / 100.0);
            assert!(k_factor >= previous);
            previous = k_factor;
        }
    }
}
