//! The demo vehicle: a 2014 mid-size car, 2.0 L turbo petrol, 8-speed FWD automatic.
//!
//! This module holds the vehicle's constants (ratios, inertias, mass, road load, full-load and
//! drag curves), the table axes the DVM uses, and closed-form formulas of a synthetic loss map
//! (the VECTO shape below). Those formulas are a fixture: the table readers' tests and the
//! benchmark use tables made from them, because their exact values are known. Neither the
//! plant's physics nor the demo vehicle's tables use them: the truth is `crate::losses` and
//! `crate::converter`, the tables in `examples/vehicle/` are what `crate::rig` measured
//! (`cargo xtask gen rig`); `cargo xtask gen vehicle` writes the residual table. Every loss is
//! a positive number of N·m that opposes forward rotation, in driving and in coasting alike.
//!
//! # Gearbox loss `L_g(gear, θ, ω_in, τ_in)` [N·m, referred to the gearbox input]
//!
//! The shape of the EU 2017/2400 (VECTO) transmission loss map, a speed-dependent drag plus a
//! share of the transmitted torque, with a viscosity factor for the oil temperature:
//!
//! `L_g = k_θ(θ)·(2.5 + 0.1·i_g + 5·n/7000) + f_T(gear)·|τ_in|`, `n` the input speed in rpm,
//!
//! - spin (drag) loss 3–8 N·m at 80 °C over 0–7000 rpm, slightly larger in the low
//!   gears (more meshes and clutch packs turning: `+0.1·i_g`);
//! - `k_θ(θ) = 2.5^((80 °C − θ)/60 K)`: 2.5× at 20 °C against 80 °C (demo vehicle data: 2–3×), 0.54× at
//!   120 °C, the exponential fall of the oil's viscosity;
//! - `f_T` = 4.0, 3.5, 3.0, 2.5, 2.0, 1.0, 2.0, 2.5 % for gears 1–8 (demo vehicle data: 2–4 %, 1 % in the
//!   direct gear, 6th, where the torque passes the planetary sets without meshing).
//!
//! # Oil pump loss `L_p(gear, θ, ω_e, τ)` [N·m, at the converter pump = engine speed]
//!
//! The pump torque is displacement × line pressure plus friction; the line pressure is raised
//! with the transmitted torque so that the clutches hold:
//!
//! `L_p = k_p(θ)·(1 + 1.5·n/7000) + 2.5·(|τ|/500 N·m)·(0.5 + 0.5·n/7000)`, `n` the engine speed
//! in rpm, `τ` the converter input torque, `k_p(θ) = 1.3^((80 °C − θ)/60 K)`:
//! 1 N·m at idle without load, 5 N·m at 7000 rpm and 500 N·m (demo vehicle data: 1–5 N·m rising with speed
//! and line pressure). The same in every gear.
//!
//! # Torque converter
//!
//! Torque ratio `TR(SR)`, piecewise linear through the demo vehicle data's points (the shape of the
//! MathWorks `sldemo_autotrans` tables): 2.23 at SR 0, 1.56 at 0.5, 1.10 at 0.8, 1.0 from
//! 0.86. The DVM's factor table is `F(SR) = 1/TR(SR)`. The capacity factor
//! `K(SR) = ω_e/√τ_pump` rises from 12.4 at SR 0 to 22 rad/s/√(N·m) at 0.94 (kept for the open
//! converter model).
//!
//! # Engine
//!
//! Full-load curve (piecewise linear, N·m over rpm): 140 @ 700, 200 @ 1000, 280 @ 1250,
//! 350 @ 1500–4500, 320 @ 5500, 295 @ 6000, 260 @ 6500, 200 @ 7000: the 350 N·m plateau of a
//! 2.0 L turbo, so the 300 and 350 N·m plateaus of the thesis test are full-load
//! limited at the start of the sweep.
//! Fuel-cut drag (friction and pumping): `D(n) = 18 + 2.5·n_k + 0.2·n_k²` N·m with `n_k` the
//! speed in 1000 rpm: 20 N·m at 800 rpm, 27 at 3000, 38 at 5500 (demo vehicle data: 20–40 N·m).
//!
//! # Residual loss
//!
//! The nominal residual ("measurement uncertainty") loss is zero over 600–7000 rpm: it is what
//! `crankcheck calibrate` replaces.

use crate::{PlantError, degc_to_k, k_to_degc, rad_s_to_rpm};

/// Gear ratios 1–8 (AWF8F35-type 8-speed automatic).
pub const GEAR_RATIOS: [f64; 8] = [5.250, 3.029, 1.950, 1.457, 1.221, 1.000, 0.809, 0.673];
/// Final drive ratio.
pub const FINAL_DRIVE_RATIO: f64 = 3.075;
/// Final drive efficiency (LossyGear rule: `τ_w = τ·i·η` driving, `τ·i/η` coasting).
pub const FINAL_DRIVE_EFFICIENCY: f64 = 0.97;
/// Vehicle mass as tested \[kg\].
pub const VEHICLE_MASS_KG: f64 = 1700.0;
/// Tyre rolling radius \[m\].
pub const TYRE_RADIUS_M: f64 = 0.32;
/// Engine + flexplate inertia [kg·m²].
pub const ENGINE_INERTIA_KGM2: f64 = 0.18;
/// Converter inertia [kg·m²].
pub const CONVERTER_INERTIA_KGM2: f64 = 0.12;
/// Gearbox inertia referred to its input shaft [kg·m²].
pub const GEARBOX_INERTIA_KGM2: f64 = 0.035;
/// Final drive + differential + half-shafts, referred to the gearbox output [kg·m²].
pub const OUTPUT_INERTIA_KGM2: f64 = 0.05;
/// Each wheel + tyre [kg·m²] (Project Chrono sedan tyre order of magnitude).
pub const WHEEL_INERTIA_KGM2: f64 = 0.78;
/// Rolling resistance coefficient \[1\].
pub const ROLLING_COEFFICIENT: f64 = 0.012;
/// Aerodynamic drag area C_d·A \[m²\].
pub const DRAG_AREA_M2: f64 = 0.68;
/// Air density [kg/m³].
pub const AIR_DENSITY_KG_M3: f64 = 1.2;
/// Standard gravity [m/s²].
pub const GRAVITY_M_S2: f64 = 9.81;

/// Torque-proportional gearbox loss share per gear 1–8.
pub const GEARBOX_TORQUE_SHARE: [f64; 8] = [0.040, 0.035, 0.030, 0.025, 0.020, 0.010, 0.020, 0.025];

/// Viscosity factor of the gearbox spin loss: 2.5× at 20 °C against 80 °C.
pub fn gearbox_temperature_factor(oil_temperature_k: f64) -> f64 {
    2.5_f64.powf((80.0 - k_to_degc(oil_temperature_k)) / 60.0)
}

/// Gearbox loss `L_g` [N·m] referred to the input, for gear 1–8 (other gears: `None`).
pub fn gearbox_loss_nm(
    gear: i32,
    oil_temperature_k: f64,
    input_speed_rad_s: f64,
    input_torque_nm: f64,
) -> Option<f64> {
    let index = usize::try_from(gear).ok()?.checked_sub(1)?;
    let ratio = *GEAR_RATIOS.get(index)?;
    let n = rad_s_to_rpm(input_speed_rad_s.abs());
    let spin =
        gearbox_temperature_factor(oil_temperature_k) * (2.5 + 0.1 * ratio + 5.0 * n / 7000.0);
    Some(spin + GEARBOX_TORQUE_SHARE[index] * input_torque_nm.abs())
}

/// Viscosity factor of the pump's drag part.
pub fn oil_pump_temperature_factor(oil_temperature_k: f64) -> f64 {
    1.3_f64.powf((80.0 - k_to_degc(oil_temperature_k)) / 60.0)
}

/// Oil pump loss `L_p` [N·m] at the converter pump, for gear 1–8 (other gears: `None`).
pub fn oil_pump_loss_nm(
    gear: i32,
    oil_temperature_k: f64,
    engine_speed_rad_s: f64,
    pump_torque_nm: f64,
) -> Option<f64> {
    if !(1..=8).contains(&gear) {
        return None;
    }
    let n = rad_s_to_rpm(engine_speed_rad_s.abs());
    let drag = oil_pump_temperature_factor(oil_temperature_k) * (1.0 + 1.5 * n / 7000.0);
    let pressure = 2.5 * (pump_torque_nm.abs() / 500.0) * (0.5 + 0.5 * n / 7000.0);
    Some(drag + pressure)
}

/// Piecewise-linear interpolation through `(x, y)` points with strictly increasing `x`,
/// clamped at both ends.
pub fn piecewise_linear(points: &[(f64, f64)], x: f64) -> f64 {
    let (first, last) = match (points.first(), points.last()) {
        (Some(first), Some(last)) => (*first, *last),
        _ => return f64::NAN,
    };
    if x <= first.0 {
        return first.1;
    }
    if x >= last.0 {
        return last.1;
    }
    for pair in points.windows(2) {
        let (x0, y0) = pair[0];
        let (x1, y1) = pair[1];
        if x <= x1 {
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
        }
    }
    last.1
}

/// Torque ratio points `(SR, TR)`.
pub const TORQUE_RATIO_POINTS: [(f64, f64); 5] = [
    (0.0, 2.23),
    (0.5, 1.56),
    (0.8, 1.10),
    (0.86, 1.0),
    (1.0, 1.0),
];

/// Converter torque ratio `TR(SR)`.
pub fn converter_torque_ratio(speed_ratio: f64) -> f64 {
    piecewise_linear(&TORQUE_RATIO_POINTS, speed_ratio)
}

/// The DVM's converter factor `F(SR) = 1/TR(SR)`.
pub fn converter_factor(speed_ratio: f64) -> f64 {
    1.0 / converter_torque_ratio(speed_ratio)
}

/// Capacity factor points `(SR, K)` [rad/s/√(N·m)], linear 12.4 → 22 over SR 0 → 0.94.
pub const CAPACITY_FACTOR_POINTS: [(f64, f64); 2] = [(0.0, 12.4), (0.94, 22.0)];

/// Converter capacity factor `K(SR)` [rad/s/√(N·m)] (defined for SR ≤ 0.94).
pub fn converter_capacity_factor(speed_ratio: f64) -> f64 {
    piecewise_linear(&CAPACITY_FACTOR_POINTS, speed_ratio)
}

/// Full-load curve points `(rpm, N·m)`.
pub const FULL_LOAD_POINTS: [(f64, f64); 9] = [
    (700.0, 140.0),
    (1000.0, 200.0),
    (1250.0, 280.0),
    (1500.0, 350.0),
    (4500.0, 350.0),
    (5500.0, 320.0),
    (6000.0, 295.0),
    (6500.0, 260.0),
    (7000.0, 200.0),
];

/// Full-load torque [N·m] at an engine speed.
pub fn full_load_torque_nm(engine_speed_rad_s: f64) -> f64 {
    piecewise_linear(&FULL_LOAD_POINTS, rad_s_to_rpm(engine_speed_rad_s))
}

/// Fuel-cut drag [N·m, positive] at an engine speed.
pub fn fuel_cut_drag_nm(engine_speed_rad_s: f64) -> f64 {
    let n_k = rad_s_to_rpm(engine_speed_rad_s.abs()) / 1000.0;
    18.0 + 2.5 * n_k + 0.2 * n_k * n_k
}

/// Oil temperature axis of the loss tables [°C].
pub const TABLE_OIL_TEMPERATURES_DEGC: [f64; 6] = [20.0, 40.0, 60.0, 80.0, 100.0, 120.0];

/// Speed axis of the loss tables \[rpm\]: 0 to 7000 in 500 rpm steps.
pub fn table_speeds_rpm() -> Vec<f64> {
    (0..=14).map(|i| f64::from(i) * 500.0).collect()
}

/// Torque axis of the loss tables [N·m]: −200 to 500 in 50 N·m steps (0 is a grid point, so
/// the kink of `|τ|` is represented exactly).
pub fn table_torques_nm() -> Vec<f64> {
    (-4..=10).map(|i| f64::from(i) * 50.0).collect()
}

/// Speed-ratio axis of the converter table.
pub const TABLE_SPEED_RATIOS: [f64; 13] = [
    0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.86, 0.9, 0.95, 1.0,
];

fn loss_table_csv(loss: impl Fn(i32, f64, f64, f64) -> Option<f64>) -> Result<String, PlantError> {
    let mut text = String::from("gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm\n");
    for gear in 1..=8 {
        for &temperature_degc in &TABLE_OIL_TEMPERATURES_DEGC {
            for speed_rpm in table_speeds_rpm() {
                for torque_nm in table_torques_nm() {
                    let value = loss(
                        gear,
                        degc_to_k(temperature_degc),
                        crate::rpm_to_rad_s(speed_rpm),
                        torque_nm,
                    )
                    .ok_or(PlantError::Parameter {
                        name: "gear",
                        expected: "1..=8",
                        actual: format!("{gear}"),
                    })?;
                    text.push_str(&format!(
                        "{gear},{temperature_degc},{speed_rpm},{torque_nm},{value:.6}\n"
                    ));
                }
            }
        }
    }
    Ok(text)
}

/// `gearbox_loss.csv`: `gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm` (input speed,
/// input torque).
pub fn gearbox_loss_csv() -> String {
    // Gears 1..=8 always have a loss, so the error branch is unreachable.
    loss_table_csv(gearbox_loss_nm).unwrap_or_default()
}

/// `oil_pump_loss.csv`: `gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm` (engine
/// speed, converter input torque).
pub fn oil_pump_loss_csv() -> String {
    loss_table_csv(oil_pump_loss_nm).unwrap_or_default()
}

/// `converter.csv`: `speed_ratio,factor` with `factor = 1/TR`.
pub fn converter_csv() -> String {
    let mut text = String::from("speed_ratio,factor\n");
    for &speed_ratio in &TABLE_SPEED_RATIOS {
        text.push_str(&format!(
            "{speed_ratio},{:.6}\n",
            converter_factor(speed_ratio)
        ));
    }
    text
}

/// `residual_loss.csv`: `speed_rpm,residual_Nm`, zeros over 600–7000 rpm every 200 rpm.
pub fn residual_loss_csv() -> String {
    let mut text = String::from("speed_rpm,residual_Nm\n");
    for i in 0..=32 {
        let speed_rpm = 600.0 + 200.0 * f64::from(i);
        text.push_str(&format!("{speed_rpm},0\n"));
    }
    text
}

/// The four nominal tables as `(file name, contents)`.
pub fn nominal_tables() -> [(&'static str, String); 4] {
    [
        ("gearbox_loss.csv", gearbox_loss_csv()),
        ("oil_pump_loss.csv", oil_pump_loss_csv()),
        ("converter.csv", converter_csv()),
        ("residual_loss.csv", residual_loss_csv()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rpm_to_rad_s;

    #[test]
    fn gearbox_loss_matches_the_spec_ranges() {
        // 3rd gear, 80 °C, 0 rpm, 0 N·m: 2.5 + 0.195 = 2.695 N·m.
        let idle = gearbox_loss_nm(3, degc_to_k(80.0), 0.0, 0.0).unwrap();
        assert!((idle - 2.695).abs() < 1e-12, "{idle}");
        // 7000 rpm: + 5 N·m.
        let fast = gearbox_loss_nm(3, degc_to_k(80.0), rpm_to_rad_s(7000.0), 0.0).unwrap();
        assert!((fast - 7.695).abs() < 1e-9, "{fast}");
        // 20 °C is 2.5× the 80 °C spin loss.
        let cold = gearbox_loss_nm(3, degc_to_k(20.0), 0.0, 0.0).unwrap();
        assert!((cold / idle - 2.5).abs() < 1e-12);
        // 6th gear: 1 % of 300 N·m on top of the spin loss; coasting torque counts by magnitude.
        let direct = gearbox_loss_nm(6, degc_to_k(80.0), 0.0, -300.0).unwrap();
        assert!((direct - (2.6 + 3.0)).abs() < 1e-12, "{direct}");
        assert_eq!(gearbox_loss_nm(0, 350.0, 0.0, 0.0), None);
        assert_eq!(gearbox_loss_nm(9, 350.0, 0.0, 0.0), None);
    }

    #[test]
    fn oil_pump_loss_spans_one_to_five_nm() {
        let low = oil_pump_loss_nm(3, degc_to_k(80.0), 0.0, 0.0).unwrap();
        let high = oil_pump_loss_nm(3, degc_to_k(80.0), rpm_to_rad_s(7000.0), 500.0).unwrap();
        assert!((low - 1.0).abs() < 1e-12);
        assert!((high - 5.0).abs() < 1e-9, "{high}");
    }

    #[test]
    fn converter_points_are_the_spec_values() {
        assert!((converter_torque_ratio(0.0) - 2.23).abs() < 1e-12);
        assert!((converter_torque_ratio(0.5) - 1.56).abs() < 1e-12);
        assert!((converter_torque_ratio(0.8) - 1.10).abs() < 1e-12);
        assert!((converter_torque_ratio(0.9) - 1.0).abs() < 1e-12);
        assert!((converter_factor(0.25) - 1.0 / 1.895).abs() < 1e-12);
        assert!((converter_capacity_factor(0.94) - 22.0).abs() < 1e-12);
    }

    #[test]
    fn engine_curves() {
        assert_eq!(full_load_torque_nm(rpm_to_rad_s(3000.0)), 350.0);
        assert!((full_load_torque_nm(rpm_to_rad_s(1200.0)) - 264.0).abs() < 1e-9);
        let drag_800 = fuel_cut_drag_nm(rpm_to_rad_s(800.0));
        assert!((drag_800 - (18.0 + 2.0 + 0.128)).abs() < 1e-9, "{drag_800}");
        let drag_5500 = fuel_cut_drag_nm(rpm_to_rad_s(5500.0));
        assert!((drag_5500 - (18.0 + 13.75 + 6.05)).abs() < 1e-9);
    }

    #[test]
    fn tables_are_small_and_complete() {
        let gearbox = gearbox_loss_csv();
        assert_eq!(gearbox.lines().count(), 1 + 8 * 6 * 15 * 15);
        assert!(gearbox.len() < 1_000_000);
        assert!(gearbox.contains("\n3,80,1000,100,"));
        assert_eq!(oil_pump_loss_csv().lines().count(), 1 + 8 * 6 * 15 * 15);
        assert_eq!(converter_csv().lines().count(), 14);
        assert_eq!(residual_loss_csv().lines().last(), Some("7000,0"));
    }

    #[test]
    fn committed_residual_table_equals_the_formula() {
        // `cargo xtask gen vehicle` writes it; a stale file fails here. The other three tables
        // of examples/vehicle are measured by the rig (`crate::rig`, `cargo xtask gen rig`).
        let committed = include_str!("../../../examples/vehicle/residual_loss.csv");
        assert!(
            residual_loss_csv() == committed,
            "examples/vehicle/residual_loss.csv is stale: run `cargo xtask gen vehicle`"
        );
    }
}
