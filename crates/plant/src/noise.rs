//! Seeded Gaussian noise for the wheel torque sensors.
//!
//! Algorithm (fixed, so results are reproducible across platforms and versions):
//! - uniform source: SplitMix64 (Steele, Lea, Flood 2014): `state += 0x9E3779B97F4A7C15`,
//!   `z = (z ^ (z >> 30))·0xBF58476D1CE4E5B9`, `z = (z ^ (z >> 27))·0x94D049BB133111EB`,
//!   `z ^ (z >> 31)`; the initial state is the seed;
//! - uniforms in (0, 1]: `u = ((z >> 11) + 1)·2⁻⁵³`;
//! - normals: Box–Muller, both outputs used: `r = √(−2 ln u₁)`, `n₁ = r·cos(2π u₂)`,
//!   `n₂ = r·sin(2π u₂)`.

use crate::math::{cos, ln, sin};

/// A standard-normal generator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianNoise {
    state: u64,
    spare: Option<f64>,
}

impl GaussianNoise {
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed,
            spare: None,
        }
    }

    /// The generator's state `(splitmix state, spare normal)`, for saving and restoring.
    pub fn to_parts(&self) -> (u64, Option<f64>) {
        (self.state, self.spare)
    }

    /// A generator in the state given by [`GaussianNoise::to_parts`].
    pub fn from_parts(state: u64, spare: Option<f64>) -> Self {
        Self { state, spare }
    }

    fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in (0, 1].
    pub fn next_uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard-normal number.
    pub fn next_normal(&mut self) -> f64 {
        if let Some(spare) = self.spare.take() {
            return spare;
        }
        let u1 = self.next_uniform();
        let u2 = self.next_uniform();
        let r = (-2.0 * ln(u1)).sqrt();
        let angle = 2.0 * std::f64::consts::PI * u2;
        self.spare = Some(r * sin(angle));
        r * cos(angle)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_value() {
        // First output of SplitMix64 from seed 0 (published reference: 0xE220A8397B1DCDAF).
        let mut g = GaussianNoise::new(0);
        assert_eq!(g.next_u64(), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn normal_moments() {
        let mut g = GaussianNoise::new(42);
        let n = 200_000;
        let samples: Vec<f64> = (0..n).map(|_| g.next_normal()).collect();
        let mean = samples.iter().sum::<f64>() / n as f64;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard error of the mean ≈ 0.0022, of the variance ≈ 0.0032.
        assert!(mean.abs() < 0.01, "{mean}");
        assert!((var - 1.0).abs() < 0.015, "{var}");
    }

    #[test]
    fn same_seed_same_stream() {
        let mut a = GaussianNoise::new(7);
        let mut b = GaussianNoise::new(7);
        let mut c = GaussianNoise::new(8);
        let xa: Vec<f64> = (0..10).map(|_| a.next_normal()).collect();
        let xb: Vec<f64> = (0..10).map(|_| b.next_normal()).collect();
        let xc: Vec<f64> = (0..10).map(|_| c.next_normal()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }
}
