//! The simulated supplier rig: measures the plant's loss and converter models on the DVM's
//! grid and writes the tables the DVM reads (`examples/vehicle/{gearbox_loss,oil_pump_loss,
//! converter}.csv`, by `cargo xtask gen rig`; formats in `docs/interface.md`, "Table files").
//!
//! So the DVM's tables are measurements of the plant, like a supplier's data of a real
//! gearbox: close to the truth, never equal to it.
//!
//! # Grid
//!
//! Gears 1–8; oil temperatures 20, 40, 60, 80, 100, 120 °C; speeds 0–7000 rpm in 500 rpm steps;
//! torques −200…1000 N·m in 50 N·m steps (1st gear with an open converter puts more than
//! 800 N·m on the gearbox input). Converter: the speed ratios 0, 0.1, …, 0.8, 0.86, 0.9, 0.95,
//! 1.
//!
//! # What is measured
//!
//! - gearbox loss at a point (gear, θ, ω_in, τ_in): spin + mesh loss of
//!   [`GearboxLossParams`], input-referred;
//! - oil pump loss at (gear, θ, ω_e, τ): the pump torque of [`OilPumpParams`] at ω_e and the
//!   line pressure the control sets for a demand τ (the table's torque axis, the converter
//!   input torque, taken as the gearbox input torque: they differ by the converter's torque
//!   ratio only while it is open, and the line pressure varies little over that). The same in
//!   every gear;
//! - converter factor `1/TR` at SR: the rig runs the converter at the pump speed that loads it
//!   with [`RigParams::converter_pump_torque_nm`] and divides the measured pump torque by the
//!   measured turbine torque. At SR = 1 the converter transmits nothing, so that point is
//!   measured at SR = 0.98, in the coupling range like SR = 1 (TR = 1 at both).
//!
//! # Measurement errors
//!
//! Every measured torque (a loss, a pump or a turbine torque) is `m = (1 + g)·x + b + σ·n`:
//! the rig torque sensor's calibration bias (g = +2 %, b = +0.2 N·m) and its noise
//! (σ = 0.3 N·m, a 0.05 % class sensor on a ±600 N·m range), n standard normal from the
//! rig's seeded stream ([`crate::noise::GaussianNoise`], seed [`RigParams::seed`] XOR a tag
//! per table), drawn in row order. Seed fixed → bit-identical files.

use crate::converter::ConverterParams;
use crate::losses::{GEARS, GearboxLossParams, OilPumpParams};
use crate::noise::GaussianNoise;
use crate::vehicle_data::{TABLE_OIL_TEMPERATURES_DEGC, TABLE_SPEED_RATIOS, table_speeds_rpm};
use crate::{degc_to_k, rpm_to_rad_s};
use std::fmt::Write as _;

/// The rig's measurement errors and operating points (Default = the rig of the demo car).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigParams {
    /// Seed of the rig's noise.
    pub seed: u64,
    /// Noise of each torque measurement, 1σ [N·m].
    pub noise_sigma_nm: f64,
    /// Calibration gain bias of the rig's torque sensors (+0.02 = reads 2 % high).
    pub bias_fraction: f64,
    /// Calibration offset of the rig's torque sensors [N·m].
    pub bias_nm: f64,
    /// Pump torque at which the converter's torque ratio is measured [N·m].
    pub converter_pump_torque_nm: f64,
    /// Speed ratio at which the SR = 1 point is measured.
    pub converter_top_speed_ratio: f64,
}

impl Default for RigParams {
    fn default() -> Self {
        Self {
            seed: 2014,
            noise_sigma_nm: 0.3,
            bias_fraction: 0.02,
            bias_nm: 0.2,
            converter_pump_torque_nm: 150.0,
            converter_top_speed_ratio: 0.98,
        }
    }
}

/// Stream tags of the three tables (ASCII "gearbox", "oilpump", "convert").
const GEARBOX_TAG: u64 = 0x0067_6561_7262_6F78;
const OIL_PUMP_TAG: u64 = 0x006F_696C_7075_6D70;
const CONVERTER_TAG: u64 = 0x0063_6F6E_7665_7274;

/// The header of the two loss tables.
pub const LOSS_HEADER: &str = "gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm";

/// Torque axis of the rig's loss tables [N·m]: −200 to 1000 in 50 N·m steps.
pub fn table_torques_nm() -> Vec<f64> {
    (-4..=20).map(|i| f64::from(i) * 50.0).collect()
}

/// The rig's torque sensor: what it reads for a true torque.
struct RigSensor {
    params: RigParams,
    noise: GaussianNoise,
}

impl RigSensor {
    fn new(params: RigParams, tag: u64) -> Self {
        Self {
            params,
            noise: GaussianNoise::new(params.seed ^ tag),
        }
    }

    /// `(1 + g)·x + b + σ·n` (module doc).
    fn measure(&mut self, true_nm: f64) -> f64 {
        let p = self.params;
        (1.0 + p.bias_fraction) * true_nm + p.bias_nm + p.noise_sigma_nm * self.noise.next_normal()
    }
}

/// A loss table in long form measured on the full grid; `loss(gear, θ K, ω rad/s, τ N·m)` is
/// the true loss, measured once per row in row order.
fn loss_table_csv(rig: &RigParams, tag: u64, loss: impl Fn(usize, f64, f64, f64) -> f64) -> String {
    let mut sensor = RigSensor::new(*rig, tag);
    let mut text = format!("{LOSS_HEADER}\n");
    let speeds_rpm = table_speeds_rpm();
    let torques_nm = table_torques_nm();
    for gear in 1..=GEARS {
        for &temperature_degc in &TABLE_OIL_TEMPERATURES_DEGC {
            for &speed_rpm in &speeds_rpm {
                for &torque_nm in &torques_nm {
                    let truth = loss(
                        gear,
                        degc_to_k(temperature_degc),
                        rpm_to_rad_s(speed_rpm),
                        torque_nm,
                    );
                    let measured = sensor.measure(truth);
                    // Writing to a String cannot fail.
                    let _ = writeln!(
                        text,
                        "{gear},{temperature_degc},{speed_rpm},{torque_nm},{measured:.6}"
                    );
                }
            }
        }
    }
    text
}

/// `gearbox_loss.csv`: the measured spin + mesh loss at the gearbox input (input speed, input
/// torque).
pub fn gearbox_loss_csv(rig: &RigParams, gearbox: &GearboxLossParams) -> String {
    loss_table_csv(rig, GEARBOX_TAG, |gear, temperature_k, speed, torque| {
        gearbox.loss_nm(gear, torque, speed, temperature_k)
    })
}

/// `oil_pump_loss.csv`: the measured pump torque at the engine speed and the line pressure for
/// the torque demand (the same in every gear).
pub fn oil_pump_loss_csv(rig: &RigParams, pump: &OilPumpParams) -> String {
    loss_table_csv(rig, OIL_PUMP_TAG, |_, temperature_k, speed, torque| {
        pump.torque_nm(speed, pump.line_pressure_pa(torque), temperature_k)
    })
}

/// The converter's true torques `(τ_p, τ_t)` at the rig's operating point for a grid speed
/// ratio: the pump speed that loads the pump with the rig's pump torque, at
/// `min(SR, converter_top_speed_ratio)`.
pub fn converter_operating_point(
    rig: &RigParams,
    converter: &ConverterParams,
    speed_ratio: f64,
) -> (f64, f64) {
    let sr = speed_ratio.min(rig.converter_top_speed_ratio);
    let pump_speed = converter.k_factor(sr) * rig.converter_pump_torque_nm.sqrt();
    converter.torques_nm(pump_speed, sr * pump_speed)
}

/// `converter.csv`: `speed_ratio,factor` with the factor measured as pump over turbine torque
/// at each grid speed ratio (module doc).
pub fn converter_csv(rig: &RigParams, converter: &ConverterParams) -> String {
    let mut sensor = RigSensor::new(*rig, CONVERTER_TAG);
    let mut text = String::from("speed_ratio,factor\n");
    for &speed_ratio in &TABLE_SPEED_RATIOS {
        let (pump, turbine) = converter_operating_point(rig, converter, speed_ratio);
        let factor = sensor.measure(pump) / sensor.measure(turbine);
        let _ = writeln!(text, "{speed_ratio},{factor:.6}");
    }
    text
}

/// The three rig tables as `(file name, contents)`, measured with the default rig on the
/// nominal plant.
pub fn nominal_tables() -> [(&'static str, String); 3] {
    let rig = RigParams::default();
    [
        (
            "gearbox_loss.csv",
            gearbox_loss_csv(&rig, &GearboxLossParams::default()),
        ),
        (
            "oil_pump_loss.csv",
            oil_pump_loss_csv(&rig, &OilPumpParams::default()),
        ),
        (
            "converter.csv",
            converter_csv(&rig, &ConverterParams::default()),
        ),
    ]
}

#[cfg(test)]
mod tests;
