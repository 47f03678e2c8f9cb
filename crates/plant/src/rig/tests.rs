//! Tests of the rig: the files parse with the plant's own reader on the full grid, a perfect
//! rig reproduces the models at the grid points, the default rig differs from them by its
//! stated bias and noise, and the committed files are what the rig writes.

use super::*;
use crate::table::LossTable;

/// A rig without errors.
fn perfect() -> RigParams {
    RigParams {
        noise_sigma_nm: 0.0,
        bias_fraction: 0.0,
        bias_nm: 0.0,
        ..RigParams::default()
    }
}

/// Every grid point `(gear, θ K, ω rad/s, τ N·m)` of the loss tables, in row order.
fn grid() -> Vec<(usize, f64, f64, f64)> {
    let mut points = Vec::new();
    for gear in 1..=GEARS {
        for &t in &TABLE_OIL_TEMPERATURES_DEGC {
            for &n in &table_speeds_rpm() {
                for &q in &table_torques_nm() {
                    points.push((gear, degc_to_k(t), rpm_to_rad_s(n), q));
                }
            }
        }
    }
    points
}

fn gearbox_truth(p: &GearboxLossParams, (g, t, w, q): (usize, f64, f64, f64)) -> f64 {
    p.spin_loss_nm(g, w, t) + p.mesh_loss_nm(g, q, w, t)
}

fn pump_truth(p: &OilPumpParams, (_, t, w, q): (usize, f64, f64, f64)) -> f64 {
    p.torque_nm(w, p.line_pressure_pa(q), t)
}

/// The table's value at every grid point, read back with the plant's reader.
fn read_back(text: &str) -> Vec<f64> {
    let table = LossTable::parse(text, "rig.csv").unwrap();
    assert_eq!(
        table.gears().collect::<Vec<_>>(),
        (1..=8).collect::<Vec<_>>()
    );
    grid()
        .into_iter()
        .map(|(g, t, w, q)| {
            let lookup = table.lookup(g as i32, t, w, q).unwrap();
            assert!(!lookup.clamped);
            lookup.value_nm
        })
        .collect()
}

#[test]
fn loss_tables_parse_on_the_full_grid() {
    let gearbox = GearboxLossParams::default();
    let text = gearbox_loss_csv(&RigParams::default(), &gearbox);
    assert_eq!(text.lines().count(), 1 + 8 * 6 * 15 * 25);
    assert_eq!(text.lines().next(), Some(LOSS_HEADER));
    assert!(text.contains("\n1,20,0,-200,"));
    assert!(text.contains("\n8,120,7000,1000,"));
    assert_eq!(read_back(&text).len(), 8 * 6 * 15 * 25);
    let axis = table_torques_nm();
    assert_eq!((axis[0], axis[4], axis[24]), (-200.0, 0.0, 1000.0));
}

#[test]
fn a_perfect_rig_reproduces_the_models_at_the_grid_points() {
    let gearbox = GearboxLossParams::default();
    let pump = OilPumpParams::default();
    let read_gearbox = read_back(&gearbox_loss_csv(&perfect(), &gearbox));
    let read_pump = read_back(&oil_pump_loss_csv(&perfect(), &pump));
    for (k, point) in grid().into_iter().enumerate() {
        // The files carry six decimals.
        assert!(
            (read_gearbox[k] - gearbox_truth(&gearbox, point)).abs() <= 5e-7,
            "{point:?}"
        );
        assert!(
            (read_pump[k] - pump_truth(&pump, point)).abs() <= 5e-7,
            "{point:?}"
        );
    }
    let converter = ConverterParams::default();
    for (sr, factor) in converter_rows(&converter_csv(&perfect(), &converter)) {
        let expected = 1.0 / converter.torque_ratio(sr);
        assert!(
            (factor - expected).abs() <= 5e-7,
            "SR {sr}: {factor} vs {expected}"
        );
    }
}

/// The residuals `measured − ((1 + g)·truth + b)` have mean 0, spread σ and no outlier.
fn check_residuals(residuals: &[f64], sigma: f64) {
    let n = residuals.len() as f64;
    let mean = residuals.iter().sum::<f64>() / n;
    let spread = (residuals.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    assert!(mean.abs() <= 4.0 * sigma / n.sqrt(), "mean {mean}");
    // The six-decimal rounding adds a negligible 3e-7 N·m of spread.
    assert!((spread / sigma - 1.0).abs() < 0.05, "spread {spread}");
    let largest = residuals.iter().map(|r| r.abs()).fold(0.0, f64::max);
    assert!(largest <= 5.0 * sigma, "largest {largest}");
}

#[test]
fn the_default_rig_reads_its_bias_and_noise() {
    let rig = RigParams::default();
    assert_eq!(
        (rig.noise_sigma_nm, rig.bias_fraction, rig.bias_nm),
        (0.3, 0.02, 0.2)
    );
    let gearbox = GearboxLossParams::default();
    let pump = OilPumpParams::default();
    let read_gearbox = read_back(&gearbox_loss_csv(&rig, &gearbox));
    let read_pump = read_back(&oil_pump_loss_csv(&rig, &pump));
    let mut gearbox_residuals = Vec::new();
    let mut pump_residuals = Vec::new();
    let mut raw_offsets = Vec::new();
    for (k, point) in grid().into_iter().enumerate() {
        let truth = gearbox_truth(&gearbox, point);
        gearbox_residuals.push(read_gearbox[k] - (1.02 * truth + 0.2));
        raw_offsets.push(read_gearbox[k] - truth - 0.02 * truth);
        pump_residuals.push(read_pump[k] - (1.02 * pump_truth(&pump, point) + 0.2));
    }
    check_residuals(&gearbox_residuals, 0.3);
    check_residuals(&pump_residuals, 0.3);
    // The offset part of the bias is visible on its own: +0.2 N·m within 4σ/√N.
    let mean = raw_offsets.iter().sum::<f64>() / raw_offsets.len() as f64;
    assert!(
        (mean - 0.2).abs() <= 4.0 * 0.3 / (raw_offsets.len() as f64).sqrt(),
        "{mean}"
    );
}

/// The `(speed_ratio, factor)` rows of a converter table.
fn converter_rows(text: &str) -> Vec<(f64, f64)> {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("speed_ratio,factor"));
    lines
        .map(|line| {
            let (sr, factor) = line.split_once(',').unwrap();
            (sr.parse().unwrap(), factor.parse().unwrap())
        })
        .collect()
}

#[test]
fn the_converter_table_is_measured_on_the_dvm_speed_ratios() {
    let rig = RigParams::default();
    let converter = ConverterParams::default();
    let rows = converter_rows(&converter_csv(&rig, &converter));
    let ratios: Vec<f64> = rows.iter().map(|r| r.0).collect();
    assert_eq!(ratios, TABLE_SPEED_RATIOS.to_vec());
    for (sr, factor) in rows {
        // Biased ratio (1.02·τ_p + 0.2)/(1.02·τ_t + 0.2); its noise
        // σ_f = f·σ·√(1/τ_p'² + 1/τ_t'²) to first order.
        let (pump, turbine) = converter_operating_point(&rig, &converter, sr);
        assert!((pump - 150.0).abs() < 1e-9, "SR {sr}: {pump}");
        let (p, t) = (1.02 * pump + 0.2, 1.02 * turbine + 0.2);
        let biased = p / t;
        let sigma = biased * 0.3 * (p.powi(-2) + t.powi(-2)).sqrt();
        assert!(
            (factor - biased).abs() <= 4.0 * sigma,
            "SR {sr}: {factor} vs {biased}"
        );
        assert!(
            (factor - 1.0 / converter.torque_ratio(sr)).abs() < 0.01,
            "SR {sr}"
        );
    }
}

#[test]
fn same_seed_same_bits_other_seed_other_noise() {
    let gearbox = GearboxLossParams::default();
    let rig = RigParams::default();
    let a = gearbox_loss_csv(&rig, &gearbox);
    assert_eq!(a, gearbox_loss_csv(&rig, &gearbox));
    let other = RigParams { seed: 7, ..rig };
    assert_ne!(a, gearbox_loss_csv(&other, &gearbox));
    // The pump table's noise is not the gearbox table's.
    let pump = OilPumpParams::default();
    let read_gearbox = read_back(&a);
    let read_pump = read_back(&oil_pump_loss_csv(&rig, &pump));
    let (mut same, mut total) = (0, 0);
    for (k, point) in grid().into_iter().enumerate().take(500) {
        let noise_g = read_gearbox[k] - (1.02 * gearbox_truth(&gearbox, point) + 0.2);
        let noise_p = read_pump[k] - (1.02 * pump_truth(&pump, point) + 0.2);
        same += usize::from((noise_g - noise_p).abs() < 1e-5);
        total += 1;
    }
    assert!(same < total / 10, "{same} of {total}");
}

#[test]
fn the_committed_tables_are_the_rig_measurements() {
    // `cargo xtask gen rig` writes these; a stale file fails here.
    let committed = [
        include_str!("../../../../examples/vehicle/gearbox_loss.csv"),
        include_str!("../../../../examples/vehicle/oil_pump_loss.csv"),
        include_str!("../../../../examples/vehicle/converter.csv"),
    ];
    for ((name, measured), file) in nominal_tables().iter().zip(committed) {
        assert!(
            measured == file,
            "examples/vehicle/{name} is stale: run `cargo xtask gen rig`"
        );
    }
}
