//! The transmission oil: kinematic viscosity over temperature.
//!
//! The law is Walther's equation as standardised in ASTM D341,
//!
//! `log10(log10(ν + 0.7)) = A − B·log10(T)`, ν in mm²/s, T in K,
//!
//! fitted through two points of a typical low-viscosity automatic transmission fluid (the
//! class of the "Dexron VI"/"Mercon LV" fluids used in current 8-speed automatics):
//!
//! - ν = 30 mm²/s at 40 °C (313.15 K),
//! - ν = 6 mm²/s at 100 °C (373.15 K).
//!
//! Through these, A = 8.5427 and B = 3.3538 (computed from the two points, not rounded); the
//! law gives ≈ 71 mm²/s at 20 °C, ≈ 9.2 mm²/s at 80 °C, ≈ 2.8 mm²/s at 150 °C and
//! ≈ 3.0·10³ mm²/s at −30 °C. It is used
//! between −30 °C and 150 °C; outside, the temperature is clamped to that range (the lower end
//! is about where a real ATF stops following the law, the upper end above any sustained sump
//! temperature).

use crate::degc_to_k;
use crate::math::{log10, pow};

/// First fit point: 40 °C and its viscosity [mm²/s].
pub const FIT_POINT_LOW: (f64, f64) = (40.0, 30.0);
/// Second fit point: 100 °C and its viscosity [mm²/s].
pub const FIT_POINT_HIGH: (f64, f64) = (100.0, 6.0);
/// Lowest temperature of the law's range [°C]; colder oil is treated as this.
pub const MIN_TEMPERATURE_DEGC: f64 = -30.0;
/// Highest temperature of the law's range [°C]; hotter oil is treated as this.
pub const MAX_TEMPERATURE_DEGC: f64 = 150.0;
/// The reference temperature of the loss models [°C]: their coefficients are stated at 80 °C,
/// a warm gearbox.
pub const REFERENCE_TEMPERATURE_DEGC: f64 = 80.0;

/// The Walther function `W(ν) = log10(log10(ν + 0.7))`.
fn walther(viscosity_mm2_s: f64) -> f64 {
    log10(log10(viscosity_mm2_s + 0.7))
}

/// The coefficients `(A, B)` of `W = A − B·log10(T)` through the two fit points.
fn walther_coefficients() -> (f64, f64) {
    let (t1, nu1) = FIT_POINT_LOW;
    let (t2, nu2) = FIT_POINT_HIGH;
    let (x1, x2) = (log10(degc_to_k(t1)), log10(degc_to_k(t2)));
    let b = (walther(nu1) - walther(nu2)) / (x2 - x1);
    (walther(nu1) + b * x1, b)
}

/// Kinematic viscosity [mm²/s] of the demo car's ATF at an oil temperature [K], by the
/// Walther/ASTM D341 law above; the temperature is clamped to −30…150 °C (a NaN temperature
/// gives NaN).
pub fn kinematic_viscosity_mm2_s(oil_temperature_k: f64) -> f64 {
    let t_k = oil_temperature_k.clamp(
        degc_to_k(MIN_TEMPERATURE_DEGC),
        degc_to_k(MAX_TEMPERATURE_DEGC),
    );
    let (a, b) = walther_coefficients();
    let w = a - b * log10(t_k);
    pow(10.0, pow(10.0, w)) - 0.7
}

/// The viscosity at an oil temperature relative to that at the 80 °C reference, `ν(T)/ν(80 °C)`:
/// the scale the viscous loss terms are multiplied by (raised to their own exponents).
pub fn viscosity_ratio(oil_temperature_k: f64) -> f64 {
    kinematic_viscosity_mm2_s(oil_temperature_k)
        / kinematic_viscosity_mm2_s(degc_to_k(REFERENCE_TEMPERATURE_DEGC))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_law_passes_through_its_two_points() {
        let at_40 = kinematic_viscosity_mm2_s(degc_to_k(40.0));
        let at_100 = kinematic_viscosity_mm2_s(degc_to_k(100.0));
        assert!((at_40 - 30.0).abs() < 1e-9, "{at_40}");
        assert!((at_100 - 6.0).abs() < 1e-9, "{at_100}");
    }

    #[test]
    fn hand_values_between_and_beyond_the_points() {
        // By hand: W(30) = log10(log10 30.7) = 0.172351, W(6) = log10(log10 6.7) = −0.082981,
        // B = 0.255332 / (log10 373.15 − log10 313.15 = 0.076131) = 3.35385,
        // A = 0.172351 + 3.35385·2.495752 = 8.54273.
        // 80 °C: W = 8.54273 − 3.35385·2.547959 = −0.002742 → 10^W = 0.993705,
        // 10^0.993705 = 9.8561 → ν = 9.156.
        let at_80 = kinematic_viscosity_mm2_s(degc_to_k(80.0));
        assert!((at_80 - 9.156).abs() < 0.005, "{at_80}");
        // 20 °C: W = 8.54273 − 3.35385·2.467090 = 0.268481 → 10^W = 1.855586 → ν = 71.01.
        let at_20 = kinematic_viscosity_mm2_s(degc_to_k(20.0));
        assert!((at_20 - 71.01).abs() < 0.05, "{at_20}");
        let (a, b) = walther_coefficients();
        assert!(
            (a - 8.54273).abs() < 1e-4 && (b - 3.35385).abs() < 1e-4,
            "{a} {b}"
        );
    }

    #[test]
    fn falls_monotonically_and_clamps_outside_its_range() {
        let mut previous = f64::INFINITY;
        for k in 0..=180 {
            let t = degc_to_k(-30.0 + f64::from(k));
            let nu = kinematic_viscosity_mm2_s(t);
            assert!(nu.is_finite() && nu > 0.0 && nu < previous, "{t} K: {nu}");
            previous = nu;
        }
        let cold = kinematic_viscosity_mm2_s(degc_to_k(-30.0));
        assert_eq!(kinematic_viscosity_mm2_s(degc_to_k(-60.0)), cold);
        let hot = kinematic_viscosity_mm2_s(degc_to_k(150.0));
        assert_eq!(kinematic_viscosity_mm2_s(degc_to_k(400.0)), hot);
        assert!((viscosity_ratio(degc_to_k(80.0)) - 1.0).abs() < 1e-15);
    }
}
