//! Tests of the loss laws: hand values (computed independently from the documented laws in
//! double precision), signs, smoothness and the slope bound of the mesh loss.

use super::*;
use crate::{degc_to_k, rpm_to_rad_s};

fn close(actual: f64, expected: f64, tolerance: f64) {
    assert!(
        (actual - expected).abs() <= tolerance,
        "expected {expected} ± {tolerance}, got {actual}"
    );
}

#[test]
fn defaults_are_valid_and_bad_parameters_are_named() {
    GearboxLossParams::default().validate().unwrap();
    FinalDriveParams::default().validate().unwrap();
    OilPumpParams::default().validate().unwrap();
    let bad = GearboxLossParams {
        clutch_gap_m: -1.0,
        ..Default::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(PlantError::Parameter {
            name: "clutch_gap_m",
            ..
        })
    ));
    let bad = OilPumpParams {
        max_pressure_pa: 1e5,
        ..Default::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(PlantError::Parameter {
            name: "max_pressure_pa",
            ..
        })
    ));
}

#[test]
fn clutch_drag_hand_values() {
    let p = GearboxLossParams::default();
    // c_lam = 8·830·ν·π(0.085⁴ − 0.07⁴)/(2·0.25e-3) with ν(80 °C) = 9.1561 mm²/s.
    close(
        p.clutch_laminar_slope_nm_s(degc_to_k(80.0)),
        0.0107687,
        1e-6,
    );
    close(
        p.clutch_laminar_slope_nm_s(degc_to_k(20.0)),
        0.0835177,
        1e-6,
    );
    // 80 °C, 100 rad/s: 1.1·tanh(1.07687/1.1) = 0.82788; odd in the slip.
    close(p.clutch_drag_nm(100.0, degc_to_k(80.0)), 0.827883, 1e-5);
    close(p.clutch_drag_nm(-100.0, degc_to_k(80.0)), -0.827883, 1e-5);
    // 20 °C, 10 rad/s: D_sat = 1.1·7.7557^0.4 = 2.6166, 2.6166·tanh(0.83518/2.6166) = 0.80534.
    close(p.clutch_drag_nm(10.0, degc_to_k(20.0)), 0.805343, 1e-5);
    // Linear at small slip, saturated at large slip.
    let small = p.clutch_drag_nm(1e-3, degc_to_k(80.0));
    close(
        small / 1e-3,
        p.clutch_laminar_slope_nm_s(degc_to_k(80.0)),
        1e-8,
    );
    close(p.clutch_drag_nm(1e4, degc_to_k(80.0)), 1.1, 1e-9);
}

#[test]
fn spin_loss_hand_values_and_range() {
    let p = GearboxLossParams::default();
    // 6th, 1000 rpm, 80 °C: 1.3·tanh(20.9) + 4·(1/7)^1.5 + 2·D(104.72 rad/s) = 3.21431.
    close(
        p.spin_loss_nm(6, rpm_to_rad_s(1000.0), degc_to_k(80.0)),
        3.214308,
        1e-5,
    );
    // 1st, 3000 rpm, 40 °C (r = 3.2765): slips 314.16 and 188.50 rad/s → 7.31513.
    close(
        p.spin_loss_nm(1, rpm_to_rad_s(3000.0), degc_to_k(40.0)),
        7.315129,
        1e-5,
    );
    // Only the magnitude of the speed counts; 0 at standstill; other gears NaN.
    let w = rpm_to_rad_s(2500.0);
    assert_eq!(p.spin_loss_nm(3, -w, 350.0), p.spin_loss_nm(3, w, 350.0));
    assert_eq!(p.spin_loss_nm(3, 0.0, 350.0), 0.0);
    assert!(p.spin_loss_nm(0, w, 350.0).is_nan() && p.spin_loss_nm(9, w, 350.0).is_nan());
    // The plausible range of an 8-speed at 80 °C over 1000–7000 rpm, every gear: 2–8 N·m,
    // rising with speed; cold oil (20 °C) ×2–3.5 at and above 1000 rpm.
    for gear in 1..=8 {
        let mut previous = 0.0;
        for k in 2..=14 {
            let w = rpm_to_rad_s(500.0 * f64::from(k));
            let warm = p.spin_loss_nm(gear, w, degc_to_k(80.0));
            assert!(
                (2.0..=8.0).contains(&warm),
                "gear {gear}, {w} rad/s: {warm}"
            );
            assert!(warm > previous);
            previous = warm;
            let ratio = p.spin_loss_nm(gear, w, degc_to_k(20.0)) / warm;
            assert!(
                (2.0..=3.5).contains(&ratio),
                "gear {gear}, {w} rad/s: {ratio}"
            );
        }
    }
}

#[test]
fn mesh_loss_hand_values_and_efficiency_shape() {
    let p = GearboxLossParams::default();
    // 3rd, 350 N·m, 300 rad/s, 80 °C: f_v = 1 + 0.25·e⁻⁶, s = 348.0057,
    // 0.025·s + 0.025·50·tanh(s/50) = 9.95631.
    close(
        p.mesh_loss_nm(3, 350.0, 300.0, degc_to_k(80.0)),
        9.956307,
        1e-5,
    );
    // 1st, coast −100 N·m, 100 rad/s, 20 °C: shares × 1.2, r^−0.05 = 0.9027 → 5.18715.
    close(
        p.mesh_loss_nm(1, -100.0, 100.0, degc_to_k(20.0)),
        5.187154,
        1e-5,
    );
    assert_eq!(p.mesh_loss_nm(4, 0.0, 100.0, 350.0), 0.0);
    // The whole loss is spin + mesh.
    let (w, t) = (rpm_to_rad_s(3000.0), degc_to_k(40.0));
    let whole = p.loss_nm(1, -100.0, w, t);
    assert_eq!(
        whole,
        p.spin_loss_nm(1, w, t) + p.mesh_loss_nm(1, -100.0, w, t)
    );
    assert!(p.mesh_loss_nm(0, 10.0, 100.0, 350.0).is_nan());
    // The efficiency rises with load and is 96–99 % at 350 N·m in every gear (warm, 2000 rpm).
    let w = rpm_to_rad_s(2000.0);
    for gear in 1..=8 {
        let efficiency = |t: f64| 1.0 - p.mesh_loss_nm(gear, t, w, degc_to_k(80.0)) / t;
        let mut previous = 0.0;
        for k in 1..=20 {
            let eta = efficiency(25.0 * f64::from(k));
            assert!(eta > previous, "gear {gear}: {eta} after {previous}");
            previous = eta;
        }
        let full = efficiency(350.0);
        assert!((0.96..=0.99).contains(&full), "gear {gear}: {full}");
        assert!(efficiency(20.0) < full - 0.005, "gear {gear}");
        // Coasting costs more than driving at the same torque magnitude.
        assert!(p.mesh_loss_nm(gear, -200.0, w, 350.0) > p.mesh_loss_nm(gear, 200.0, w, 350.0));
    }
}

/// Central difference of `f` at `x` with step `h`.
fn slope(f: impl Fn(f64) -> f64, x: f64, h: f64) -> f64 {
    (f(x + h) - f(x - h)) / (2.0 * h)
}

#[test]
fn mesh_loss_slope_is_bounded_and_continuous() {
    let p = GearboxLossParams::default();
    let mut steepest: f64 = 0.0;
    for gear in 1..=8 {
        for &t_degc in &[-30.0, 20.0, 80.0, 150.0] {
            for &w in &[0.0, 20.0, 100.0, 700.0] {
                let f = |t: f64| p.mesh_loss_nm(gear, t, w, degc_to_k(t_degc));
                let mut last_slope = slope(f, -1200.0, 1e-4);
                for k in -12_000..=12_000 {
                    let t = 0.1 * f64::from(k);
                    let d = slope(f, t, 1e-4);
                    assert!(d.abs() <= 0.15, "gear {gear} at {t} N·m: {d}");
                    // C¹: the slope changes little over 0.1 N·m, also across 0 (a kink there
                    // would jump by 2·1.2·(k_g + c_g) ≥ 0.05).
                    assert!((d - last_slope).abs() < 0.01, "gear {gear} at {t} N·m");
                    assert!(f(t) >= 0.0);
                    steepest = steepest.max(d.abs());
                    last_slope = d;
                }
            }
        }
    }
    assert!(steepest > 0.05, "{steepest}");
}

#[test]
fn spin_loss_is_smooth_in_speed() {
    let p = GearboxLossParams::default();
    for gear in 1..=8 {
        let f = |w: f64| p.spin_loss_nm(gear, w, degc_to_k(60.0));
        let mut last = slope(f, 0.05, 1e-4);
        for k in 1..=7500 {
            let w = 0.1 * f64::from(k);
            let d = slope(f, w, 1e-4);
            assert!(d.is_finite() && d >= 0.0, "gear {gear} at {w}: {d}");
            assert!(
                (d - last).abs() < 0.01,
                "gear {gear} at {w}: {d} after {last}"
            );
            last = d;
        }
    }
}

#[test]
fn final_drive_hand_values_and_shape() {
    let p = FinalDriveParams::default();
    // 1500 N·m at the output = 487.80 N·m at the input, 300 rad/s, 80 °C: 14.7121.
    close(p.loss_nm(1500.0, 300.0, degc_to_k(80.0)), 14.712102, 1e-5);
    // Coast −600 N·m, 200 rad/s, 40 °C: 7.40389.
    close(p.loss_nm(-600.0, 200.0, degc_to_k(40.0)), 7.403888, 1e-5);
    assert_eq!(p.loss_nm(0.0, 0.0, 350.0), 0.0);
    // η = x/(x + L) near 0.97 at 500 N·m input, 3000 rpm input.
    let x = 500.0;
    let loss = p.loss_nm(x * p.ratio, rpm_to_rad_s(3000.0), degc_to_k(80.0));
    let eta = x / (x + loss);
    assert!((0.965..=0.975).contains(&eta), "{eta}");
    // Continuous through 0 torque: the slope is small on both sides.
    let f = |t: f64| p.loss_nm(t, 100.0, 350.0);
    for k in -100..=100 {
        let d = slope(f, f64::from(k) * 0.5, 1e-4);
        assert!(d.abs() < 0.02, "{k}: {d}");
    }
}

#[test]
fn line_pressure_hand_values() {
    let p = OilPumpParams::default();
    // C = 0.12·0.0114·0.078·8 = 8.53632e-4 N·m/Pa.
    close(p.clutch_capacity_nm_per_pa, 8.53632e-4, 1e-12);
    close(p.line_pressure_pa(0.0), 6e5, 1e-6);
    // 350 N·m: 6e5 + 1.95·348.0057/8.53632e-4 = 13.9497 bar.
    close(p.line_pressure_pa(350.0), 1_394_969.19, 0.5);
    close(p.line_pressure_pa(-100.0), 823_912.64, 0.5);
    assert_eq!(p.line_pressure_pa(1000.0), 20e5);
}

#[test]
fn pump_torque_hand_values_and_range() {
    let p = OilPumpParams::default();
    let idle = rpm_to_rad_s(750.0);
    // Idle, 6 bar, 80 °C: 6e5·14e-6/(2π·0.85) + 0.3 + 0.8·750/7000 = 1.95854.
    close(
        p.torque_nm(idle, p.line_pressure_pa(0.0), degc_to_k(80.0)),
        1.958540,
        1e-5,
    );
    // 7000 rpm at 500 N·m demand: 5.65495.
    let top = rpm_to_rad_s(7000.0);
    close(
        p.torque_nm(top, p.line_pressure_pa(500.0), degc_to_k(80.0)),
        5.654951,
        1e-5,
    );
    // 2000 rpm, 350 N·m, 20 °C: 5.12875.
    let w = rpm_to_rad_s(2000.0);
    close(
        p.torque_nm(w, p.line_pressure_pa(350.0), degc_to_k(20.0)),
        5.128750,
        1e-5,
    );
    // 0 at standstill, smoothly; the magnitude of the speed counts.
    assert_eq!(p.torque_nm(0.0, 10e5, 350.0), 0.0);
    let small = p.torque_nm(1e-3, 10e5, 350.0);
    assert!(small > 0.0 && small < 0.01, "{small}");
    assert_eq!(p.torque_nm(-w, 10e5, 350.0), p.torque_nm(w, 10e5, 350.0));
    // 2–6 N·m warm over idle to 7000 rpm and 0–500 N·m.
    for k in 0..=10 {
        let w = idle + (top - idle) * f64::from(k) / 10.0;
        for t in [0.0, 250.0, 500.0] {
            let torque = p.torque_nm(w, p.line_pressure_pa(t), degc_to_k(80.0));
            assert!(
                (1.9..=6.0).contains(&torque),
                "{w} rad/s, {t} N·m: {torque}"
            );
        }
    }
}
