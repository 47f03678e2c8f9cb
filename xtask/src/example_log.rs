//! `cargo xtask gen example-log`: the example measurement log
//! `examples/logs/thesis_3rd_gear.csv`, made by a quasi-static forward calculation.
//!
//! The log imitates the thesis's test (3rd gear, lock-up clutch closed, warm oil): from
//! ≈ 1200 rpm, three full-load-limited torque plateaus at 250, 300 and 350 N·m, each held up to
//! 4000 rpm and followed by a coast-down with fuel cut, sampled at 100 Hz with INCA-style column
//! names (those nominated in `examples/vehicle/vehicle.toml`).
//!
//! # Forward calculation
//!
//! The true crankshaft torque `τ_true` (engine inertia excluded, the quantity the ECM claims to
//! report) follows the driver's schedule below. The vehicle is a point mass whose acceleration
//! sets the engine acceleration `α_e`; the driveline is pushed forward quasi-statically at every
//! sample with the demo vehicle's parameters (`ChainParameters::default()`) and the demo tables
//! beside `vehicle.toml` (lock-up closed: turbine speed = engine speed, converter factor 1):
//!
//! ```text
//! τ_unc  = τ_true − J_e·α_e                       engine inertia
//! τ_oil  = τ_unc − J_conv·α_e                     converter inertia
//! τ_eff  = τ_oil − L_p(gear, θ, ω_e, τ_oil)       oil pump loss at the pump-side torque
//! τ_in   = τ_eff                                  converter locked, F = 1
//! τ_mesh = τ_in − J_gb·α_e                        gearbox inertia (input-referred)
//! τ_o    = i_g·(τ_mesh − L_g(gear, θ, ω_t, τ_mesh))  gearbox loss at the mesh torque, ratio
//! τ_o'   = τ_o − J_o·α_e/i_g                      output inertia
//! τ_w    = τ_o'·i_fd·η_fd   (τ_o' ≥ 0)            final drive, Modelica LossyGear rule
//! τ_w    = τ_o'·i_fd/η_fd   (τ_o' < 0)
//! ```
//!
//! The wheel torque splits equally between the wheels; the right sensor is mounted inverted:
//! `left = τ_w/2`, `right = −τ_w/2`, each with seeded Gaussian noise (σ = 4 N·m).
//! The vehicle (the demo vehicle: 1700 kg, 0.32 m tyre radius, four wheels of 0.78 kg·m², rolling
//! coefficient 0.012, C_d·A 0.68 m², air 1.2 kg/m³) obeys
//! `(m + 4·J_wheel/r²)·a = τ_w/r − c_rr·m·g − ½·ρ·C_dA·v²` with `v = ω_e·r/(i_g·i_fd)`,
//! `a = α_e·r/(i_g·i_fd)`; `α_e` is solved by fixed-point iteration at each sample (τ_w depends
//! on α_e through the inertias) and the speed advances by Heun's method.
//! Speeds carry seeded noise of σ = 1 rpm.
//!
//! The ECM reference is the truth with a small, documented error: a gain error of +1.5 % and a
//! CAN transport delay of 30 ms: `τ_ref(t) = 1.015·τ_true(t − 0.03 s)`.
//!
//! # Driver schedule
//!
//! 3 s at 60 N·m; then for each level 250, 300, 350 N·m: the torque moves to the level along a
//! raised cosine over 1 s and is held until 4000 rpm; then it moves to the fuel-cut drag
//! `−(18 + 2.5·n + 0.2·n²)` N·m (n in 1000 rpm) over 0.6 s and the car coasts down to 1500 rpm
//! (1100 rpm after the last plateau). Oil temperature rises linearly from 82 to 88 °C.
//! The vehicle's constants, the fuel-cut drag and the noise generator (SplitMix64 with the
//! Box–Muller transform) are the plant's (`crankcheck_plant::vehicle_data`, `::noise`), so each is
//! defined once; the seed is fixed, so the file is the same on every run.

use crate::util::root;
use anyhow::{Context, Result, bail};
use crankcheck::params::ChainParameters;
use crankcheck::table::LossMap;
use crankcheck::table::csv::parse_loss_map;
use crankcheck_plant::noise::GaussianNoise;
use crankcheck_plant::vehicle_data::{
    AIR_DENSITY_KG_M3, DRAG_AREA_M2, GRAVITY_M_S2, ROLLING_COEFFICIENT, TYRE_RADIUS_M,
    VEHICLE_MASS_KG, WHEEL_INERTIA_KGM2, fuel_cut_drag_nm,
};
use std::fmt::Write as _;
use std::path::Path;

const SAMPLE_STEP_S: f64 = 0.01;
const GEAR: i32 = 3;
const REFERENCE_GAIN: f64 = 1.015;
const REFERENCE_DELAY_SAMPLES: usize = 3;
const WHEEL_NOISE_NM: f64 = 4.0;
const SPEED_NOISE_RPM: f64 = 1.0;
const SEED: u64 = 0x5eed_2014_0003_0001;

/// The columns of the log, in order.
const HEADER: &str = "time,sVcWts_Tq_WhlFL,sVcWts_Tq_WhlFR,sVcEc_n_Eng,sVcTc_n_Turb,\
sVcTc_n_GbxOut,sVcTc_D_GearAT,sVcTc_T_Atf,sVcTc_B_LockUpClsd,sVcDtcAtf_Tq_CrShPtCAN,\
sVcEc_r_AccPed,sVcVeh_v_Veh";

pub fn run() -> Result<()> {
    let root = root();
    let vehicle = root.join("examples").join("vehicle");
    let gearbox = load_map(&vehicle.join("gearbox_loss.csv"))?;
    let pump = load_map(&vehicle.join("oil_pump_loss.csv"))?;
    let text = generate(&ChainParameters::default(), &gearbox, &pump)?;
    let out = root.join("examples").join("logs");
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let path = out.join("thesis_3rd_gear.csv");
    std::fs::write(&path, &text).with_context(|| format!("writing {}", path.display()))?;
    eprintln!("xtask: wrote {} ({} bytes)", path.display(), text.len());
    Ok(())
}

fn load_map(path: &Path) -> Result<LossMap> {
    let text = std::fs::read_to_string(path).with_context(|| {
        format!(
            "reading {} (run `cargo xtask gen rig` first)",
            path.display()
        )
    })?;
    Ok(parse_loss_map(&path.display().to_string(), &text)?)
}

/// What the driver asks for in a phase.
#[derive(Clone, Copy, Debug)]
enum Phase {
    /// Constant torque for a time.
    Hold { torque_nm: f64, until_s: f64 },
    /// A plateau held up to an engine speed.
    Plateau { torque_nm: f64, until_rpm: f64 },
    /// Fuel cut down to an engine speed.
    Coast { until_rpm: f64 },
}

fn schedule() -> Vec<Phase> {
    let mut phases = vec![Phase::Hold {
        torque_nm: 60.0,
        until_s: 3.0,
    }];
    for (k, level) in [250.0, 300.0, 350.0].into_iter().enumerate() {
        phases.push(Phase::Plateau {
            torque_nm: level,
            until_rpm: 4000.0,
        });
        phases.push(Phase::Coast {
            until_rpm: if k == 2 { 1100.0 } else { 1500.0 },
        });
    }
    phases
}

/// Raised-cosine blend from 0 to 1 over `duration_s`.
fn blend(elapsed_s: f64, duration_s: f64) -> f64 {
    if elapsed_s >= duration_s {
        1.0
    } else {
        0.5 - 0.5 * (std::f64::consts::PI * elapsed_s / duration_s).cos()
    }
}

/// The forward driveline at one instant: the wheel torque sum [N·m] at the sensors.
struct Driveline<'a> {
    p: &'a ChainParameters,
    gearbox: &'a LossMap,
    pump: &'a LossMap,
    ratio: f64,
}

impl Driveline<'_> {
    fn wheel_torque(
        &self,
        true_nm: f64,
        speed_rad_s: f64,
        accel_rad_s2: f64,
        oil_k: f64,
    ) -> Result<f64> {
        let j = &self.p.inertia;
        let unc = true_nm - j.engine_kgm2 * accel_rad_s2;
        let oil = unc - j.converter_kgm2 * accel_rad_s2;
        let eff = oil - self.pump.lookup(GEAR, oil_k, speed_rad_s, oil)?.value;
        let mesh = eff - j.gearbox_kgm2 * accel_rad_s2;
        let out = self.ratio * (mesh - self.gearbox.lookup(GEAR, oil_k, speed_rad_s, mesh)?.value);
        let out = out - j.output_kgm2 * accel_rad_s2 / self.ratio;
        let (i_fd, eta) = (self.p.final_drive_ratio, self.p.final_drive_efficiency);
        Ok(if out >= 0.0 {
            out * i_fd * eta
        } else {
            out * i_fd / eta
        })
    }

    /// Engine acceleration that the vehicle's equation of motion gives for `true_nm`.
    fn acceleration(&self, true_nm: f64, speed_rad_s: f64, oil_k: f64, guess: f64) -> Result<f64> {
        let overall = self.ratio * self.p.final_drive_ratio;
        let r = TYRE_RADIUS_M;
        let v = speed_rad_s * r / overall;
        let road = ROLLING_COEFFICIENT * VEHICLE_MASS_KG * GRAVITY_M_S2
            + 0.5 * AIR_DENSITY_KG_M3 * DRAG_AREA_M2 * v * v;
        let mass = VEHICLE_MASS_KG + 4.0 * WHEEL_INERTIA_KGM2 / (r * r);
        let mut accel = guess;
        for _ in 0..30 {
            let wheel = self.wheel_torque(true_nm, speed_rad_s, accel, oil_k)?;
            let next = (wheel / r - road) / mass * overall / r;
            if (next - accel).abs() < 1e-12 {
                return Ok(next);
            }
            accel = next;
        }
        Ok(accel)
    }
}

/// The log's text.
pub fn generate(p: &ChainParameters, gearbox: &LossMap, pump: &LossMap) -> Result<String> {
    let ratio = p
        .gear_ratio(GEAR)
        .context("the demo vehicle has no 3rd gear ratio")?;
    let line = Driveline {
        p,
        gearbox,
        pump,
        ratio,
    };
    let rpm = std::f64::consts::PI / 30.0;
    let mut noise = GaussianNoise::new(SEED);
    let phases = schedule();
    let mut phase = 0;
    let mut phase_start_s = 0.0;
    let mut phase_start_torque = 60.0;
    let mut speed = 1200.0 * rpm;
    let mut accel = 0.0;
    let mut history: Vec<f64> = Vec::new();
    let mut text = String::with_capacity(1 << 20);
    text.push_str(HEADER);
    text.push('\n');
    let total_guess_s = 120.0;
    for k in 0.. {
        let t = k as f64 * SAMPLE_STEP_S;
        if t > 300.0 {
            bail!("the schedule did not finish within 300 s");
        }
        // Phase transitions.
        let done = match phases[phase] {
            Phase::Hold { until_s, .. } => t >= until_s,
            Phase::Plateau { until_rpm, .. } => speed >= until_rpm * rpm,
            Phase::Coast { until_rpm } => speed <= until_rpm * rpm,
        };
        if done {
            phase_start_torque = *history.last().unwrap_or(&60.0);
            phase += 1;
            phase_start_s = t;
            if phase == phases.len() {
                break;
            }
        }
        let elapsed = t - phase_start_s;
        let (torque, pedal) = match phases[phase] {
            Phase::Hold { torque_nm, .. } => (torque_nm, 15.0),
            Phase::Plateau { torque_nm, .. } => (
                phase_start_torque + (torque_nm - phase_start_torque) * blend(elapsed, 1.0),
                100.0 * torque_nm / 350.0,
            ),
            Phase::Coast { .. } => {
                let target = -fuel_cut_drag_nm(speed);
                (
                    phase_start_torque + (target - phase_start_torque) * blend(elapsed, 0.6),
                    0.0,
                )
            }
        };
        let oil_k = 273.15 + 82.0 + 6.0 * (t / total_guess_s).min(1.0);
        accel = line.acceleration(torque, speed, oil_k, accel)?;
        let wheel = line.wheel_torque(torque, speed, accel, oil_k)?;
        history.push(torque);
        let reference =
            REFERENCE_GAIN * history[history.len().saturating_sub(1 + REFERENCE_DELAY_SAMPLES)];

        let left = 0.5 * wheel + WHEEL_NOISE_NM * noise.next_normal();
        let right = -0.5 * wheel + WHEEL_NOISE_NM * noise.next_normal();
        let n_engine = speed / rpm + SPEED_NOISE_RPM * noise.next_normal();
        let n_turbine = speed / rpm + SPEED_NOISE_RPM * noise.next_normal();
        let n_output = speed / rpm / ratio + SPEED_NOISE_RPM * noise.next_normal();
        let v_kmh = speed / (ratio * p.final_drive_ratio) * TYRE_RADIUS_M * 3.6;
        writeln!(
            text,
            "{t:.2},{left:.2},{right:.2},{n_engine:.2},{n_turbine:.2},{n_output:.2},{GEAR},\
             {:.2},1,{reference:.2},{pedal:.1},{v_kmh:.2}",
            oil_k - 273.15
        )?;

        // Heun's method for the engine speed.
        let predicted = speed + SAMPLE_STEP_S * accel;
        let accel_next = line.acceleration(torque, predicted, oil_k, accel)?;
        speed += 0.5 * SAMPLE_STEP_S * (accel + accel_next);
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_log_is_what_the_forward_calculation_gives() {
        let root = root();
        let vehicle = root.join("examples").join("vehicle");
        let gearbox = load_map(&vehicle.join("gearbox_loss.csv")).expect("demo table");
        let pump = load_map(&vehicle.join("oil_pump_loss.csv")).expect("demo table");
        let text = generate(&ChainParameters::default(), &gearbox, &pump).expect("generated");
        let committed = std::fs::read_to_string(
            root.join("examples")
                .join("logs")
                .join("thesis_3rd_gear.csv"),
        )
        .expect("committed log");
        assert!(
            text == committed,
            "examples/logs/thesis_3rd_gear.csv is stale: run `cargo xtask gen example-log`"
        );
        assert!(text.len() < 2 << 20, "the log should stay below 2 MB");
    }

    #[test]
    fn final_drive_follows_the_lossy_gear_rule() {
        // With no inertia and no loss: driving τ_w = τ·i_g·i_fd·η, coasting τ_w = τ·i_g·i_fd/η.
        let flat = |loss: f64| {
            LossMap::from_fn(
                &[3],
                crankcheck::table::Axis::new(vec![300.0]).unwrap(),
                crankcheck::table::Axis::new(vec![0.0]).unwrap(),
                crankcheck::table::Axis::new(vec![0.0]).unwrap(),
                move |_, _, _, _| loss,
            )
            .unwrap()
        };
        let (gearbox, pump) = (flat(0.0), flat(0.0));
        let p = ChainParameters::default();
        let line = Driveline {
            p: &p,
            gearbox: &gearbox,
            pump: &pump,
            ratio: 1.95,
        };
        let driving = line.wheel_torque(100.0, 300.0, 0.0, 353.15).unwrap();
        assert!((driving - 100.0 * 1.95 * 3.075 * 0.97).abs() < 1e-9);
        let coasting = line.wheel_torque(-30.0, 300.0, 0.0, 353.15).unwrap();
        assert!((coasting + 30.0 * 1.95 * 3.075 / 0.97).abs() < 1e-9);
    }
}
