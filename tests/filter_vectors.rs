//! The filters, the gradient and the amplitude spectrum against vectors computed by
//! scipy 1.16.3 / numpy 2.3.5
//! (`tests/vectors/generate_filter_vectors.py` writes them).
//!
//! The causal chain's filter for any sequence of steps (`signal::step_filter`) is checked
//! against the same `sosfilt` vectors at constant steps, and against an independent numpy
//! implementation of its per-step discretization under a seeded sequence of changing steps
//! (`tests/vectors/generate_step_filter_vectors.py` writes `step_filter.csv`).
//!
//! Agreement criteria (all must hold to 1e-9):
//! * filter coefficients and `sosfilt_zi`: elementwise relative, `|r − s| ≤ 1e-9·|s|`; an exact
//!   zero in scipy (the padded first-order section) must be an exact zero here;
//! * filtered signals and gradients: elementwise, relative to the signal's scale,
//!   `|r_i − s_i| ≤ 1e-9·max(|s_i|, max_j |s_j|)`. A filtered signal crosses zero and settles
//!   anywhere, so a pure elementwise relative error is meaningless near zero; the error is
//!   measured against the size of the signal itself, with every sample checked.

use crankcheck::signal::derivative::{BackwardDifference, gradient};
use crankcheck::signal::filter::{Sos, butter_lowpass};
use crankcheck::signal::spectrum::{Window, amplitude_spectrum};
use crankcheck::signal::step_filter::{StepFilterState, StepSections};
use std::collections::BTreeMap;
use std::path::PathBuf;

const TOLERANCE: f64 = 1e-9;

fn vector_path(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/vectors")
        .join(file)
}

/// All columns of a numeric CSV file by header name.
fn read_columns(file: &str) -> BTreeMap<String, Vec<f64>> {
    let mut reader = csv::Reader::from_path(vector_path(file)).unwrap();
    let headers: Vec<String> = reader
        .headers()
        .unwrap()
        .iter()
        .map(str::to_owned)
        .collect();
    let mut columns: BTreeMap<String, Vec<f64>> =
        headers.iter().map(|h| (h.clone(), Vec::new())).collect();
    for record in reader.records() {
        let record = record.unwrap();
        for (h, v) in headers.iter().zip(record.iter()) {
            columns.get_mut(h).unwrap().push(v.parse().unwrap());
        }
    }
    columns
}

fn case_name(order: usize, fs: f64, fc: f64) -> String {
    format!("o{order}_fs{fs}_fc{fc}")
}

struct SosRow {
    order: usize,
    fs: f64,
    fc: f64,
    section: usize,
    coefficients: [f64; 6],
    zi: [f64; 2],
}

fn read_sos_rows() -> Vec<SosRow> {
    let mut reader = csv::Reader::from_path(vector_path("butter_sos.csv")).unwrap();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            let f = |i: usize| r[i].parse::<f64>().unwrap();
            SosRow {
                order: r[0].parse().unwrap(),
                fs: f(1),
                fc: f(2),
                section: r[3].parse().unwrap(),
                coefficients: [f(4), f(5), f(6), f(7), f(8), f(9)],
                zi: [f(10), f(11)],
            }
        })
        .collect()
}

/// The distinct (order, fs, cutoff) cases in file order.
fn cases(rows: &[SosRow]) -> Vec<(usize, f64, f64)> {
    let mut out: Vec<(usize, f64, f64)> = Vec::new();
    for r in rows {
        if r.section == 0 {
            out.push((r.order, r.fs, r.fc));
        }
    }
    out
}

fn relative_error(actual: f64, expected: f64) -> f64 {
    if expected == 0.0 {
        if actual == 0.0 { 0.0 } else { f64::INFINITY }
    } else {
        (actual - expected).abs() / expected.abs()
    }
}

/// Largest `|r_i − s_i| / max(|s_i|, max_j |s_j|)`.
fn scaled_error(actual: &[f64], expected: &[f64]) -> f64 {
    assert_eq!(actual.len(), expected.len());
    let scale = expected.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    assert!(scale > 0.0);
    actual
        .iter()
        .zip(expected)
        .map(|(a, e)| (a - e).abs() / e.abs().max(scale))
        .fold(0.0, f64::max)
}

fn design(order: usize, fs: f64, fc: f64) -> Sos {
    butter_lowpass(order, fc, fs).unwrap()
}

#[test]
fn vectors_cover_orders_one_to_six_and_two_sample_rates() {
    let rows = read_sos_rows();
    let cases = cases(&rows);
    assert_eq!(cases.len(), 36);
    for order in 1..=6 {
        for fs in [100.0, 1000.0] {
            assert!(cases.iter().any(|c| c.0 == order && c.1 == fs));
        }
    }
}

#[test]
fn butter_sections_and_steady_state_match_scipy() {
    let rows = read_sos_rows();
    let mut worst = 0.0_f64;
    for (order, fs, fc) in cases(&rows) {
        let sos = design(order, fs, fc);
        let expected: Vec<&SosRow> = rows
            .iter()
            .filter(|r| r.order == order && r.fs == fs && r.fc == fc)
            .collect();
        assert_eq!(sos.len(), expected.len(), "sections of {order}/{fs}/{fc}");
        let zi = sos.steady_state();
        for (row, (section, zi)) in expected.iter().zip(sos.sections().iter().zip(&zi)) {
            let got = section.to_row();
            for (k, (&g, &e)) in got.iter().zip(row.coefficients.iter()).enumerate() {
                let err = relative_error(g, e);
                worst = worst.max(err);
                assert!(
                    err <= TOLERANCE,
                    "order {order}, fs {fs}, fc {fc}, section {}, coefficient {k}: {g} vs scipy {e}",
                    row.section
                );
            }
            for (k, (&g, &e)) in zi.iter().zip(row.zi.iter()).enumerate() {
                let err = relative_error(g, e);
                worst = worst.max(err);
                assert!(
                    err <= TOLERANCE,
                    "order {order}, fs {fs}, fc {fc}, section {}, zi{k}: {g} vs scipy {e}",
                    row.section
                );
            }
        }
    }
    println!("largest relative coefficient error: {worst:e}");
}

#[test]
fn causal_filtering_matches_sosfilt_with_steady_state_start() {
    let x = &read_columns("signal.csv")["x"];
    let expected = read_columns("sosfilt.csv");
    let rows = read_sos_rows();
    let mut worst = 0.0_f64;
    for (order, fs, fc) in cases(&rows) {
        let y = design(order, fs, fc).filter_causal(x);
        let err = scaled_error(&y, &expected[&case_name(order, fs, fc)]);
        worst = worst.max(err);
        assert!(err <= TOLERANCE, "sosfilt {order}/{fs}/{fc}: error {err:e}");
    }
    println!("largest scaled sosfilt error: {worst:e}");
}

#[test]
fn zero_phase_filtering_matches_sosfiltfilt() {
    let x = &read_columns("signal.csv")["x"];
    let expected = read_columns("sosfiltfilt.csv");
    let rows = read_sos_rows();
    let mut worst = 0.0_f64;
    for (order, fs, fc) in cases(&rows) {
        let y = design(order, fs, fc).filtfilt(x).unwrap();
        let err = scaled_error(&y, &expected[&case_name(order, fs, fc)]);
        worst = worst.max(err);
        assert!(
            err <= TOLERANCE,
            "sosfiltfilt {order}/{fs}/{fc}: error {err:e}"
        );
    }
    println!("largest scaled sosfiltfilt error: {worst:e}");
}

#[test]
fn gradient_matches_numpy_uniform_and_non_uniform() {
    let c = read_columns("gradient.csv");
    for kind in ["uniform", "nonuniform"] {
        let g = gradient(&c[&format!("y_{kind}")], &c[&format!("t_{kind}")]);
        let err = scaled_error(&g, &c[&format!("gradient_{kind}")]);
        println!("gradient {kind}: scaled error {err:e}");
        assert!(err <= TOLERANCE, "gradient {kind}: error {err:e}");
    }
}

#[test]
fn amplitude_spectrum_matches_numpy_rfft() {
    let x = &read_columns("signal.csv")["x"];
    let c = read_columns("spectrum.csv");
    for (window, label) in [(Window::Rectangular, "rectangular"), (Window::Hann, "hann")] {
        let s = amplitude_spectrum(x, 100.0, window).unwrap();
        let f_err = scaled_error(&s.frequency_hz, &c["frequency_hz"]);
        let a_err = scaled_error(&s.amplitude, &c[&format!("amplitude_{label}")]);
        println!("spectrum {label}: frequency error {f_err:e}, amplitude error {a_err:e}");
        assert!(
            f_err <= TOLERANCE && a_err <= TOLERANCE,
            "{label}: {f_err:e} {a_err:e}"
        );
    }
}

/// Runs the step filter of `order`/`cutoff_hz` over `x` at the times `t`, returning the
/// output and its backward difference with each sample's step.
fn run_step_filter(order: usize, cutoff_hz: f64, t: &[f64], x: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut sos = StepSections::new(order, cutoff_hz, t[1] - t[0]).unwrap();
    let mut state = StepFilterState::steady(sos.len(), x[0]);
    let mut rate = BackwardDifference::new();
    let (mut y, mut dydt) = (vec![x[0]], vec![rate.update(0.0, x[0])]);
    for k in 1..x.len() {
        let h = t[k] - t[k - 1];
        if h != sos.step_s() {
            sos.set_step(h).unwrap();
        }
        let v = state.step(&sos, x[k]);
        y.push(v);
        dydt.push(rate.update(h, v));
    }
    (y, dydt)
}

#[test]
fn step_filter_at_a_constant_step_matches_sosfilt() {
    let x = &read_columns("signal.csv")["x"];
    let expected = read_columns("sosfilt.csv");
    let rows = read_sos_rows();
    let mut worst = 0.0_f64;
    for (order, fs, fc) in cases(&rows) {
        let t: Vec<f64> = (0..x.len()).map(|k| k as f64 / fs).collect();
        let (y, _) = run_step_filter(order, fc, &t, x);
        let err = scaled_error(&y, &expected[&case_name(order, fs, fc)]);
        worst = worst.max(err);
        assert!(
            err <= TOLERANCE,
            "step filter {order}/{fs}/{fc}: error {err:e}"
        );
    }
    println!("largest scaled step filter error against sosfilt: {worst:e}");
}

#[test]
fn step_filter_under_changing_steps_matches_the_numpy_reference() {
    let columns = read_columns("step_filter.csv");
    let (t, x) = (&columns["t"], &columns["x"]);
    let steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    // The sequence really is what the generator says: 1 µs steps, steps beyond the 1 Hz
    // filter's Nyquist limit (0.45 s), many changes.
    assert!(steps.iter().any(|&h| h < 1.001e-6) && steps.iter().any(|&h| h > 0.45));
    assert!(steps.windows(2).filter(|w| w[0] != w[1]).count() > 200);
    let mut cases = 0;
    let mut worst = (0.0_f64, 0.0_f64);
    for name in columns.keys().filter_map(|k| k.strip_prefix("y_")) {
        // `o{order}_fc{cutoff}`
        let (order, cutoff) = name[1..].split_once("_fc").unwrap();
        let (order, cutoff): (usize, f64) = (order.parse().unwrap(), cutoff.parse().unwrap());
        let (y, dydt) = run_step_filter(order, cutoff, t, x);
        let expected_y = &columns[&format!("y_{name}")];
        let expected_d = &columns[&format!("dydt_{name}")];
        let err = scaled_error(&y, expected_y);
        assert!(err <= TOLERANCE, "{name}: output error {err:e}");
        // Outputs that agree to ε give differences that agree to 2ε/h (1 µs steps!).
        let eps = err * expected_y.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        for k in 1..y.len() {
            let allowed = 2.0 * eps.max(1e-300) / steps[k - 1] + 1e-9 * expected_d[k].abs();
            assert!(
                (dydt[k] - expected_d[k]).abs() <= allowed,
                "{name} sample {k}: {} vs {}",
                dydt[k],
                expected_d[k]
            );
        }
        worst = (worst.0.max(err), worst.1.max(eps));
        cases += 1;
    }
    assert_eq!(cases, 7);
    println!(
        "largest scaled step filter error under changing steps: {:e} ({:e} absolute)",
        worst.0, worst.1
    );
}
