//! Unit-to-unit variation: one car off the line, drawn from a seed.
//!
//! Seed 0 is the nominal car (every factor 1, every offset 0). Any other seed draws each
//! deviation from a normal distribution with the spread below (1σ), truncated at 3σ (a draw
//! beyond is redrawn: production's end-of-line tests reject such units). The draws come from
//! the unit's own SplitMix64 stream ([`crate::noise::GaussianNoise`] seeded with
//! `STREAM_BASE ^ seed`), in the order of the fields, so a unit is the same on every platform
//! and other seeded noise (sensors, rig) never shares its stream.
//!
//! | deviation | 1σ | reasoning |
//! |---|---|---|
//! | gearbox spin loss factor | 10 % | clutch clearances, seal and bearing scatter |
//! | gearbox mesh loss factor | 10 % | tooth flank finish, bearing preload |
//! | oil pump loss factor | 10 % | pump clearances, pressure regulator tolerance |
//! | final drive loss factor | 10 % | hypoid/helical contact pattern, preload |
//! | inertia factor | 3 % | casting and machining tolerances of the rotating parts |
//! | converter K-factor factor | 3 % | the capacity tolerance band of a converter data sheet |
//! | wheel torque sensor gains | 0.5 % | each sensor's calibration |
//! | wheel torque sensor offsets | 2 N·m | each sensor's zero drift |
//! | ECM torque gain factor | 2 % | the engine model's calibration against the dyno |
//! | ECM torque offset | 3 N·m | the torque model's zero |
//! | ECM friction model error | 4 N·m | the friction map's error at the unit's running-in state |

use crate::noise::GaussianNoise;

/// The stream tag XOR-ed with the unit seed (ASCII "unit_var").
pub const STREAM_BASE: u64 = 0x756E_6974_5F76_6172;
/// The truncation of every draw, in standard deviations.
pub const TRUNCATION_SIGMAS: f64 = 3.0;

/// The spreads (1σ) of the deviations, in the order of [`UnitVariation::values`].
pub const SIGMAS: [f64; 13] = [
    0.10, 0.10, 0.10, 0.10, 0.03, 0.03, 0.005, 0.005, 2.0, 2.0, 0.02, 3.0, 4.0,
];

/// One unit's deviations from the nominal car (factors multiply the nominal value, offsets
/// and errors add to it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitVariation {
    pub gearbox_spin_loss_factor: f64,
    pub gearbox_mesh_loss_factor: f64,
    pub oil_pump_loss_factor: f64,
    pub final_drive_loss_factor: f64,
    /// Every rotating inertia of the driveline, scaled alike.
    pub inertia_factor: f64,
    pub converter_k_factor_factor: f64,
    pub wheel_sensor_gain_left: f64,
    pub wheel_sensor_gain_right: f64,
    pub wheel_sensor_offset_left_nm: f64,
    pub wheel_sensor_offset_right_nm: f64,
    /// The ECM's modeled torque over the true one, apart from offset and friction error.
    pub ecm_torque_gain_factor: f64,
    pub ecm_torque_offset_nm: f64,
    pub ecm_friction_error_nm: f64,
}

impl Default for UnitVariation {
    fn default() -> Self {
        Self::nominal()
    }
}

/// A standard-normal draw truncated at ±[`TRUNCATION_SIGMAS`] (redrawn beyond).
fn truncated_normal(noise: &mut GaussianNoise) -> f64 {
    loop {
        let z = noise.next_normal();
        if z.abs() <= TRUNCATION_SIGMAS {
            return z;
        }
    }
}

impl UnitVariation {
    /// The nominal car: factors 1, offsets 0.
    pub fn nominal() -> Self {
        Self::from_deviations([0.0; 13])
    }

    /// The unit of `unit_seed`: the nominal car for 0, else a draw (module doc).
    pub fn draw(unit_seed: u32) -> Self {
        if unit_seed == 0 {
            return Self::nominal();
        }
        let mut noise = GaussianNoise::new(STREAM_BASE ^ u64::from(unit_seed));
        let mut deviations = [0.0; 13];
        for (deviation, sigma) in deviations.iter_mut().zip(SIGMAS) {
            *deviation = sigma * truncated_normal(&mut noise);
        }
        Self::from_deviations(deviations)
    }

    /// The unit whose deviations from nominal are `d`, in the order of [`UnitVariation::values`].
    fn from_deviations(d: [f64; 13]) -> Self {
        Self {
            gearbox_spin_loss_factor: 1.0 + d[0],
            gearbox_mesh_loss_factor: 1.0 + d[1],
            oil_pump_loss_factor: 1.0 + d[2],
            final_drive_loss_factor: 1.0 + d[3],
            inertia_factor: 1.0 + d[4],
            converter_k_factor_factor: 1.0 + d[5],
            wheel_sensor_gain_left: 1.0 + d[6],
            wheel_sensor_gain_right: 1.0 + d[7],
            wheel_sensor_offset_left_nm: d[8],
            wheel_sensor_offset_right_nm: d[9],
            ecm_torque_gain_factor: 1.0 + d[10],
            ecm_torque_offset_nm: d[11],
            ecm_friction_error_nm: d[12],
        }
    }

    /// Every deviation from nominal (factor − 1, or the offset), in field order.
    pub fn values(&self) -> [f64; 13] {
        [
            self.gearbox_spin_loss_factor - 1.0,
            self.gearbox_mesh_loss_factor - 1.0,
            self.oil_pump_loss_factor - 1.0,
            self.final_drive_loss_factor - 1.0,
            self.inertia_factor - 1.0,
            self.converter_k_factor_factor - 1.0,
            self.wheel_sensor_gain_left - 1.0,
            self.wheel_sensor_gain_right - 1.0,
            self.wheel_sensor_offset_left_nm,
            self.wheel_sensor_offset_right_nm,
            self.ecm_torque_gain_factor - 1.0,
            self.ecm_torque_offset_nm,
            self.ecm_friction_error_nm,
        ]
    }
}

/// The unit of `unit_seed` ([`UnitVariation::draw`]).
pub fn draw(unit_seed: u32) -> UnitVariation {
    UnitVariation::draw(unit_seed)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_zero_is_the_nominal_car() {
        let unit = draw(0);
        assert_eq!(unit, UnitVariation::default());
        assert_eq!(unit.gearbox_spin_loss_factor, 1.0);
        assert_eq!(unit.ecm_friction_error_nm, 0.0);
        assert!(unit.values().iter().all(|&d| d == 0.0));
    }

    #[test]
    fn same_seed_same_unit_other_seed_other_unit() {
        let a = draw(17);
        assert_eq!(a, draw(17));
        let b = draw(18);
        assert_ne!(a, b);
        // Every deviation differs (a shared stream would repeat some).
        assert!(a.values().iter().zip(b.values()).all(|(x, y)| *x != y));
        assert_ne!(a, UnitVariation::nominal());
    }

    #[test]
    fn spreads_match_the_stated_sigmas_and_the_truncation() {
        let units: Vec<[f64; 13]> = (1..=2000).map(|seed| draw(seed).values()).collect();
        for (k, sigma) in SIGMAS.iter().enumerate() {
            let n = units.len() as f64;
            let mean = units.iter().map(|u| u[k]).sum::<f64>() / n;
            let variance = units.iter().map(|u| (u[k] - mean).powi(2)).sum::<f64>() / (n - 1.0);
            // A normal truncated at 3σ has σ·0.9866; the sample's own error is ≈ 1.6 %.
            let spread = variance.sqrt();
            assert!(
                (spread / sigma - 1.0).abs() < 0.10,
                "field {k}: {spread} vs {sigma}"
            );
            assert!(mean.abs() < 0.1 * sigma, "field {k}: mean {mean}");
            let largest = units.iter().map(|u| u[k].abs()).fold(0.0, f64::max);
            assert!(largest <= 3.0 * sigma, "field {k}: {largest}");
            assert!(largest > 2.0 * sigma, "field {k}: {largest}");
        }
    }
}
