//! The `crankcheck` binary end to end: exit codes, error messages, output files.
//!
//! Two kinds of fixtures:
//! - a small *hand-calculated* vehicle in a temporary folder: constant loss tables (gearbox
//!   5 N·m, oil pump 2 N·m), converter factor 1, zero residual, and logs at constant or
//!   uniformly changing speed whose wheel torques are pushed forward by hand below;
//! - the demo vehicle and example log of the repository (`examples/`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_crankcheck");

/// The repository's root (two folders above this crate's manifest).
fn repo() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.join("../..").canonicalize().unwrap()
}

fn run(args: &[&str], cwd: &Path) -> (i32, String, String) {
    let Output {
        status,
        stdout,
        stderr,
    } = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the binary runs");
    let stdout = String::from_utf8_lossy(&stdout).into_owned();
    let stderr = String::from_utf8_lossy(&stderr).into_owned();
    assert!(
        !stderr.contains("panicked"),
        "the binary panicked:\n{stderr}"
    );
    (status.code().expect("exited normally"), stdout, stderr)
}

/// `crankcheck verify LOG --vehicle vehicle.toml --out out --no-plots` in `cwd`.
fn verify_no_plots(log: &str, cwd: &Path) -> (i32, String, String) {
    run(
        &[
            "verify",
            log,
            "--vehicle",
            "vehicle.toml",
            "--out",
            "out",
            "--no-plots",
        ],
        cwd,
    )
}

// The hand-calculated vehicle: the demo vehicle's ratios and inertias.
const I_G3: f64 = 1.95;
const I_FD: f64 = 3.075;
const ETA_FD: f64 = 0.97;
const J_OUTPUT: f64 = 0.05;
const J_GEARBOX: f64 = 0.035;
const J_CONVERTER: f64 = 0.12;
const J_ENGINE: f64 = 0.18;
const GEARBOX_LOSS: f64 = 5.0;
const PUMP_LOSS: f64 = 2.0;

const VEHICLE_TOML: &str = r#"
[driveline]
final_drive_ratio = 3.075
final_drive_efficiency = 0.97
gear_ratios = [5.250, 3.029, 1.950, 1.457, 1.221, 1.000, 0.809, 0.673]

[inertia]
output_kgm2 = 0.05
gearbox_kgm2 = 0.035
converter_kgm2 = 0.12
engine_kgm2 = 0.18

[tables]
gearbox_loss = "gb.csv"
oil_pump_loss = "pump.csv"
converter = "tc.csv"
residual_loss = "res.csv"

[signals]
time = { column = "t", unit = "s" }
wheelTorqueLeft = { column = "TqL", unit = "N.m" }
wheelTorqueRight = { column = "TqR", unit = "N.m" }
engineSpeed = { column = "nEng", unit = "rpm" }
turbineSpeed = { column = "nTurb", unit = "rpm" }
gearboxOutputSpeed = { column = "nOut", unit = "rpm" }
gear = { column = "gear", unit = "1" }
oilTemperature = { column = "Toil", unit = "degC" }
lockupClosed = { column = "lu", unit = "1" }
referenceTorque = { column = "TqRef", unit = "N.m" }
"#;

fn constant_loss_map(loss: f64) -> String {
    let mut text = String::from("gear,oil_temperature_degC,speed_rpm,torque_Nm,loss_Nm\n");
    for t in [20, 120] {
        for n in [0, 7000] {
            for q in [-500, 800] {
                text.push_str(&format!("3,{t},{n},{q},{loss}\n"));
            }
        }
    }
    text
}

/// A temporary folder with the hand-calculated vehicle.
fn vehicle_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    let p = dir.path();
    std::fs::write(p.join("vehicle.toml"), VEHICLE_TOML).unwrap();
    std::fs::write(p.join("gb.csv"), constant_loss_map(GEARBOX_LOSS)).unwrap();
    std::fs::write(p.join("pump.csv"), constant_loss_map(PUMP_LOSS)).unwrap();
    std::fs::write(p.join("tc.csv"), "speed_ratio,factor\n0,1\n1,1\n").unwrap();
    std::fs::write(p.join("res.csv"), "speed_rpm,residual_Nm\n600,0\n7000,0\n").unwrap();
    dir
}

/// Wheel torque sum for a converter-side torque `tau_conv` (after the residual, before the
/// engine inertia) at engine acceleration `alpha_e`, 3rd gear, lock-up closed, pushed forward
/// by hand through the chain's stages (stages 8 → 3).
fn wheel_sum_from_converter(tau_conv: f64, alpha_e: f64) -> f64 {
    let tau_oil = tau_conv - J_CONVERTER * alpha_e; // stage 8
    let tau_eff = tau_oil - PUMP_LOSS; // stage 7, constant loss
    let tau_in = tau_eff; // stage 6, F = 1
    let tau_mesh = tau_in - J_GEARBOX * alpha_e; // stage 5 (turbine = engine speed)
    let tau_o = I_G3 * (tau_mesh - GEARBOX_LOSS); // stage 4
    let tau_o = tau_o - J_OUTPUT * alpha_e / I_G3; // stage 3, output inertia
    if tau_o >= 0.0 {
        tau_o * I_FD * ETA_FD
    } else {
        tau_o * I_FD / ETA_FD
    }
}

/// A log: `n` samples at 100 Hz, engine speed `n0 + rate·t` [rpm, rpm/s], the crankshaft
/// torque `crank(t)` (engine inertia excluded) and the reference `reference(t)`.
fn write_log(
    path: &Path,
    samples: usize,
    n0_rpm: f64,
    rate_rpm_s: f64,
    crank: impl Fn(f64) -> f64,
    reference: impl Fn(f64) -> f64,
) {
    let alpha_e = rate_rpm_s * std::f64::consts::PI / 30.0;
    let mut text = String::from("t,TqL,TqR,nEng,nTurb,nOut,gear,Toil,lu,TqRef\n");
    for k in 0..samples {
        let t = k as f64 * 0.01;
        let n = n0_rpm + rate_rpm_s * t;
        // Stage 10 backwards: τ_unc = τ_crank − J_e·α_e; the residual is zero.
        let w = wheel_sum_from_converter(crank(t) - J_ENGINE * alpha_e, alpha_e);
        // Right sensor inverted: τ_w = τ_L − τ_R with τ_L = τ_w/2, τ_R = −τ_w/2.
        text.push_str(&format!(
            "{t},{},{},{n},{n},{},3,85,1,{}\n",
            w / 2.0,
            -w / 2.0,
            n / I_G3,
            reference(t)
        ));
    }
    std::fs::write(path, text).unwrap();
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("written");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|c| c.parse().expect("number")).collect())
        .collect();
    (header, rows)
}

const SPEC_COLUMNS: [&str; 20] = [
    "time",
    "crankshaftTorque",
    "torque.wheelSum",
    "torque.gearboxOutput",
    "torque.gearboxInput",
    "torque.converterEfficiency",
    "torque.oilPump",
    "torque.converter",
    "crankshaftTorqueVariant[1]",
    "crankshaftTorqueVariant[2]",
    "crankshaftTorqueVariant[3]",
    "crankshaftTorqueVariant[4]",
    "referenceTorqueFiltered",
    "deviation",
    "relativeDeviation",
    "withinTolerance",
    "evaluationValid",
    "tableClamped",
    "inputValid",
    "gearboxLossIterations",
];

#[test]
fn constant_plateau_recovers_the_hand_calculated_torque_and_passes() {
    let dir = vehicle_dir();
    let log = dir.path().join("plateau.csv");
    // 250 N·m at a constant 2500 rpm: no inertia terms. By hand:
    // τ_eff = 250 − 2 = 248, τ_o = 1.95·(248 − 5) = 473.85, τ_w = 473.85·3.075·0.97 = 1413.36...
    let expected_wheel = 473.85 * 3.075 * 0.97;
    assert!((wheel_sum_from_converter(250.0, 0.0) - expected_wheel).abs() < 1e-9);
    write_log(&log, 400, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    let (code, stdout, stderr) = run(
        &[
            "verify",
            "plateau.csv",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "out",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "stdout:\n{stdout}\nstderr:\n{stderr}");
    assert!(stdout.contains("PASS"), "{stdout}");
    let (header, rows) = read_csv(&dir.path().join("out").join("processed.csv"));
    assert_eq!(header, SPEC_COLUMNS);
    assert_eq!(rows.len(), 400);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for row in &rows {
        assert!(
            (row[col("crankshaftTorque")] - 250.0).abs() < 1e-6,
            "{row:?}"
        );
        assert!((row[col("torque.wheelSum")] - expected_wheel).abs() < 1e-6);
        assert!((row[col("torque.gearboxOutput")] - 473.85).abs() < 1e-6);
        assert!((row[col("torque.oilPump")] - 250.0).abs() < 1e-6);
        assert!(row[col("deviation")].abs() < 1e-6);
    }
    assert!(rows.iter().all(|r| r[col("evaluationValid")] == 1.0));
    for file in [
        "report.md",
        "torques.svg",
        "deviation.svg",
        "signals.svg",
        "residual.svg",
        // The one traction plateau's zoom.
        "plateau_1.svg",
    ] {
        assert!(
            dir.path().join("out").join(file).is_file(),
            "{file} missing"
        );
    }
}

#[test]
fn reference_eight_percent_high_fails_with_exit_1() {
    let dir = vehicle_dir();
    let log = dir.path().join("high.csv");
    // Truth 250 N·m, ECM says 270 N·m: deviation −20 N·m = −7.4 % of 270, outside ±5 %.
    write_log(&log, 400, 2500.0, 0.0, |_| 250.0, |_| 270.0);
    let (code, stdout, _) = verify_no_plots("high.csv", dir.path());
    assert_eq!(code, 1, "{stdout}");
    assert!(stdout.contains("FAIL"), "{stdout}");
    assert!(
        stdout.contains("-20.00"),
        "mean deviation −20 N·m expected:\n{stdout}"
    );
}

#[test]
fn accelerating_plateau_compensates_the_inertias() {
    let dir = vehicle_dir();
    let log = dir.path().join("ramp.csv");
    // 300 N·m while the engine accelerates by 500 rpm/s (α_e = 52.36 rad/s²); the wheel
    // torque carries the inertia terms computed by hand in `wheel_sum_from_converter`.
    write_log(&log, 600, 1500.0, 500.0, |_| 300.0, |_| 300.0);
    let (code, stdout, stderr) = verify_no_plots("ramp.csv", dir.path());
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let (header, rows) = read_csv(&dir.path().join("out").join("processed.csv"));
    let crank = header.iter().position(|h| h == "crankshaftTorque").unwrap();
    let no_inertia = header
        .iter()
        .position(|h| h == "crankshaftTorqueVariant[2]")
        .unwrap();
    // Away from the ends, the zero-phase filter passes the ramp unchanged.
    let mid = &rows[300];
    assert!((mid[crank] - 300.0).abs() < 0.05, "{}", mid[crank]);
    // Without engine inertia the processed torque lacks J_e·α_e = 0.18·52.36 = 9.42 N·m.
    let j_alpha = 0.18 * 500.0 * std::f64::consts::PI / 30.0;
    assert!(
        (mid[no_inertia] - (300.0 - j_alpha)).abs() < 0.05,
        "{}",
        mid[no_inertia]
    );
}

#[test]
fn wrong_column_name_is_an_error_naming_file_and_close_match() {
    let dir = vehicle_dir();
    let log = dir.path().join("plateau.csv");
    write_log(&log, 200, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    let text = std::fs::read_to_string(&log)
        .unwrap()
        .replacen("nEng", "nEngine", 1);
    std::fs::write(&log, text).unwrap();
    let (code, _, stderr) = run(
        &[
            "verify",
            "plateau.csv",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "out",
        ],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(stderr.contains("plateau.csv"), "{stderr}");
    assert!(stderr.contains("no column `nEng`"), "{stderr}");
    assert!(stderr.contains("engineSpeed"), "{stderr}");
    assert!(stderr.contains("close matches: `nEngine`"), "{stderr}");
    assert!(!dir.path().join("out").join("processed.csv").exists());
}

#[test]
fn non_numeric_cell_is_an_error_naming_line_and_column() {
    let dir = vehicle_dir();
    let log = dir.path().join("plateau.csv");
    write_log(&log, 200, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    let mut lines: Vec<String> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    // Line 7 of the file (the header is line 1), column 10 (TqRef).
    let mut cells: Vec<&str> = lines[6].split(',').collect();
    cells[9] = "n/a";
    lines[6] = cells.join(",");
    std::fs::write(&log, lines.join("\n") + "\n").unwrap();
    let (code, _, stderr) = run(
        &["verify", "plateau.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains("plateau.csv:7: column 10 `TqRef`: expected a number, found `n/a`"),
        "{stderr}"
    );
}

#[test]
fn missing_table_file_is_an_error_naming_it() {
    let dir = vehicle_dir();
    std::fs::remove_file(dir.path().join("pump.csv")).unwrap();
    let log = dir.path().join("plateau.csv");
    write_log(&log, 200, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    let (code, _, stderr) = run(
        &["verify", "plateau.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(stderr.contains("pump.csv: cannot read"), "{stderr}");
}

#[test]
fn bad_table_content_is_refused_with_line_and_column() {
    let dir = vehicle_dir();
    std::fs::write(
        dir.path().join("tc.csv"),
        "speed_ratio,factor\n0,1\n0.5,one\n1,1\n",
    )
    .unwrap();
    let log = dir.path().join("plateau.csv");
    write_log(&log, 200, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    let (code, _, stderr) = run(
        &["verify", "plateau.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(stderr.contains("tc.csv:3"), "{stderr}");
    assert!(stderr.contains("factor"), "{stderr}");
}

#[test]
fn bad_vehicle_toml_is_an_error_naming_line_and_column() {
    let dir = vehicle_dir();
    let log = dir.path().join("plateau.csv");
    write_log(&log, 200, 2500.0, 0.0, |_| 250.0, |_| 250.0);

    // An unknown key (a misspelt inertia) on line 12 (the text starts with an empty line).
    let text = VEHICLE_TOML.replace(
        "engine_kgm2 = 0.18",
        "engine_kgm2 = 0.18\nengine_kg_m2 = 0.2",
    );
    std::fs::write(dir.path().join("vehicle.toml"), text).unwrap();
    let (code, _, stderr) = run(
        &["verify", "plateau.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(stderr.contains("vehicle.toml"), "{stderr}");
    assert!(stderr.contains("engine_kg_m2"), "{stderr}");
    assert!(stderr.contains("line 12"), "{stderr}");

    // A speed nominated in degC: `engineSpeed = ` is line 23; `engineSpeed = { ` (16),
    // `column = "nEng", ` (17) and `unit = ` (7) put the unit's value at column 41.
    let text = VEHICLE_TOML.replace(
        r#"engineSpeed = { column = "nEng", unit = "rpm" }"#,
        r#"engineSpeed = { column = "nEng", unit = "degC" }"#,
    );
    std::fs::write(dir.path().join("vehicle.toml"), text).unwrap();
    let (code, _, stderr) = run(
        &["verify", "plateau.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains("vehicle.toml:23:41: `signals.engineSpeed.unit`"),
        "{stderr}"
    );
}

#[test]
fn missing_log_and_bad_arguments_exit_2() {
    let dir = vehicle_dir();
    let (code, _, stderr) = run(
        &["verify", "nowhere.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(stderr.contains("nowhere.csv"), "{stderr}");
    let (code, _, _) = run(&["verify"], dir.path());
    assert_eq!(code, 2);
    let (code, stdout, _) = run(&["--help"], dir.path());
    assert_eq!(code, 0);
    assert!(stdout.contains("verify") && stdout.contains("calibrate"));
}

#[test]
fn a_folder_of_logs_is_verified_log_by_log() {
    let dir = vehicle_dir();
    let logs = dir.path().join("logs");
    std::fs::create_dir(&logs).unwrap();
    write_log(&logs.join("a.csv"), 300, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    write_log(&logs.join("b.csv"), 300, 2500.0, 0.0, |_| 250.0, |_| 270.0);
    let (code, stdout, _) = verify_no_plots("logs", dir.path());
    // b fails, so the batch exits 1; each log has its own folder.
    assert_eq!(code, 1, "{stdout}");
    assert!(dir.path().join("out/a/processed.csv").is_file());
    assert!(dir.path().join("out/b/processed.csv").is_file());
    assert!(
        stdout.contains("2 logs: 1 pass, 1 fail, 0 error"),
        "{stdout}"
    );
}

#[test]
fn calibrate_recovers_a_constant_residual_and_writes_a_valid_table() {
    let dir = vehicle_dir();
    let log = dir.path().join("coast.csv");
    // Coast-down from 4500 rpm at −150 rpm/s; the engine produces τ_conv + J_e·α_e with
    // τ_conv = −35 N·m delivered to the converter, while the ECM reports −30 N·m, so
    // Δ = τ_ref − τ_conv − J_e·α_e = +5 N·m − J_e·α_e at every speed (the fit with engine
    // inertia influence). The crankshaft torque handed to `write_log` is τ_conv + J_e·α_e.
    let alpha = -150.0 * std::f64::consts::PI / 30.0;
    write_log(
        &log,
        1800,
        4500.0,
        -150.0,
        |_| -35.0 + J_ENGINE * alpha,
        |_| -30.0,
    );
    let (code, stdout, stderr) = run(
        &[
            "calibrate",
            "coast.csv",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "fit/residual.csv",
            "--model",
            "line",
            "--plot",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let text = std::fs::read_to_string(dir.path().join("fit/residual.csv")).unwrap();
    let curve = crankcheck::table::csv::parse_residual("residual.csv", &text)
        .expect("the chain's parser accepts the written table");
    assert!(curve.x().len() >= 2);
    for &y in curve.y() {
        // The zero-phase filter's start-up at the log's ends bends the filtered speed ramp, so
        // the accelerations (and with them the inertia terms) are off in the first and last
        // second; the fit over all samples carries a little of that.
        let expected = 5.0 - J_ENGINE * alpha;
        assert!(
            (y - expected).abs() < 0.2,
            "residual {y} N·m, expected {expected} N·m"
        );
    }
    // The speeds lie inside the coast-down's range 1800–4500 rpm (rad/s inside).
    let rpm = |w: f64| w * 30.0 / std::f64::consts::PI;
    assert!(rpm(curve.x()[0]) >= 1790.0 && rpm(*curve.x().last().unwrap()) <= 4510.0);
    assert!(dir.path().join("fit/residual.svg").is_file());

    // The piecewise model also writes a table the parser accepts.
    let (code, stdout, stderr) = run(
        &[
            "calibrate",
            "coast.csv",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "pw.csv",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let text = std::fs::read_to_string(dir.path().join("pw.csv")).unwrap();
    crankcheck::table::csv::parse_residual("pw.csv", &text).expect("valid table");
    assert!(stdout.contains("piecewise: break at"), "{stdout}");
}

#[test]
fn spectrum_finds_a_sine_in_a_raw_column() {
    let dir = tempfile::tempdir().unwrap();
    // 2 N·m at 3 Hz on 100 N·m, 100 Hz for 10 s: the bin at 3 Hz holds amplitude 2.
    let mut text = String::from("time,sig\n");
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        text.push_str(&format!(
            "{t},{}\n",
            100.0 + 2.0 * (2.0 * std::f64::consts::PI * 3.0 * t).sin()
        ));
    }
    std::fs::write(dir.path().join("log.csv"), text).unwrap();
    let (code, stdout, stderr) = run(
        &["spectrum", "log.csv", "--signal", "sig", "--out", "s"],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(stdout.contains("at 3.000 Hz"), "{stdout}");
    let (header, rows) = read_csv(&dir.path().join("s/spectrum_sig.csv"));
    assert_eq!(header, ["frequency_Hz", "amplitude"]);
    let bin = rows
        .iter()
        .find(|r| (r[0] - 3.0).abs() < 1e-9)
        .expect("3 Hz bin");
    assert!((bin[1] - 2.0).abs() < 1e-6, "{}", bin[1]);
    assert!(dir.path().join("s/spectrum_sig.svg").is_file());

    let (code, _, stderr) = run(&["spectrum", "log.csv", "--signal", "sgi"], dir.path());
    assert_eq!(code, 2);
    assert!(stderr.contains("`sgi` is neither"), "{stderr}");
    assert!(stderr.contains("`sig`"), "{stderr}");
}

#[test]
fn example_log_passes_and_its_reference_eight_percent_high_fails() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle = repo().join("examples/vehicle/vehicle.toml");
    let log = repo().join("examples/logs/thesis_3rd_gear.csv");
    let out = dir.path().join("out");
    let (code, stdout, stderr) = run(
        &[
            "verify",
            log.to_str().unwrap(),
            "--vehicle",
            vehicle.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let (header, rows) = read_csv(&out.join("processed.csv"));
    assert_eq!(header, SPEC_COLUMNS);
    assert!(rows.len() > 5000);
    // The log's ECM reference lags 30 ms (documented in xtask/src/example_log.rs).
    assert!(stdout.contains("delay of the reference: 30."), "{stdout}");
    // The log's reference is 1.015 × the true torque, which the forward calculation pushed
    // through the same tables; so on the 250 N·m plateau (5–9 s, see the scenario in
    // xtask/src/example_log.rs) the processed torque is the truth: crank/ref = 1/1.015.
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let plateau: Vec<&Vec<f64>> = rows.iter().filter(|r| (5.0..9.0).contains(&r[0])).collect();
    let ratio = plateau
        .iter()
        .map(|r| r[col("crankshaftTorque")] / r[col("referenceTorqueFiltered")])
        .sum::<f64>()
        / plateau.len() as f64;
    assert!((ratio - 1.0 / 1.015).abs() < 1e-3, "ratio {ratio}");

    // The same log with the ECM torque 8 % high.
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    let header_line = lines.next().unwrap();
    let reference = header_line
        .split(',')
        .position(|h| h == "sVcDtcAtf_Tq_CrShPtCAN")
        .unwrap();
    let mut scaled = String::from(header_line);
    scaled.push('\n');
    for line in lines {
        let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
        let value: f64 = cells[reference].parse().unwrap();
        cells[reference] = format!("{}", value * 1.08);
        scaled.push_str(&cells.join(","));
        scaled.push('\n');
    }
    let high = dir.path().join("high.csv");
    std::fs::write(&high, scaled).unwrap();
    let (code, stdout, _) = run(
        &[
            "verify",
            high.to_str().unwrap(),
            "--vehicle",
            vehicle.to_str().unwrap(),
            "--out",
            dir.path().join("out_high").to_str().unwrap(),
            "--no-plots",
        ],
        dir.path(),
    );
    assert_eq!(code, 1, "{stdout}");
}

#[test]
fn spectrum_of_a_nominated_signal_is_in_si_units() {
    let dir = vehicle_dir();
    // Engine speed 3000 rpm with 60 rpm at 2 Hz; nominated in rpm, analysed in rad/s:
    // 60 rpm = 60·2π/60 rad/s = 2π rad/s = 6.2832 rad/s.
    let mut text = String::from("t,TqL,TqR,nEng,nTurb,nOut,gear,Toil,lu,TqRef\n");
    for k in 0..1000 {
        let t = k as f64 * 0.01;
        let n = 3000.0 + 60.0 * (2.0 * std::f64::consts::PI * 2.0 * t).sin();
        text.push_str(&format!("{t},0,0,{n},{n},0,3,85,1,0\n"));
    }
    std::fs::write(dir.path().join("log.csv"), text).unwrap();
    let (code, stdout, stderr) = run(
        &[
            "spectrum",
            "log.csv",
            "--signal",
            "engineSpeed",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "s",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(stdout.contains("amplitude unit: rad/s"), "{stdout}");
    let (_, rows) = read_csv(&dir.path().join("s/spectrum_engineSpeed.csv"));
    let bin = rows
        .iter()
        .find(|r| (r[0] - 2.0).abs() < 1e-9)
        .expect("2 Hz bin");
    assert!(
        (bin[1] - 2.0 * std::f64::consts::PI).abs() < 1e-6,
        "{}",
        bin[1]
    );
}

#[test]
fn auto_zero_removes_the_sensor_offsets() {
    let dir = vehicle_dir();
    let text = VEHICLE_TOML.replace(
        "[tables]",
        "[wheel_sensors]\nauto_zero_window_s = [0.0, 0.99]\n\n[tables]",
    );
    std::fs::write(dir.path().join("vehicle.toml"), text).unwrap();
    // Offsets +10 N·m (left) and −6 N·m (right). Standstill (true torque 0) for the first
    // second, then 250 N·m at 2500 rpm; the wheel torque for 250 N·m is the hand calculation
    // of `wheel_sum_from_converter`.
    let w = wheel_sum_from_converter(250.0, 0.0);
    let mut log = String::from("t,TqL,TqR,nEng,nTurb,nOut,gear,Toil,lu,TqRef\n");
    for k in 0..900 {
        let t = k as f64 * 0.01;
        let (left, right, reference) = if t < 1.0 {
            (10.0, -6.0, 0.0)
        } else {
            (w / 2.0 + 10.0, -w / 2.0 - 6.0, 250.0)
        };
        let n = 2500.0;
        log.push_str(&format!(
            "{t},{left},{right},{n},{n},{},3,85,1,{reference}\n",
            n / I_G3
        ));
    }
    std::fs::write(dir.path().join("log.csv"), log).unwrap();
    let (code, stdout, stderr) = run(
        &["verify", "log.csv", "--out", "out", "--no-plots"],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(
        stdout.contains("offsets +10.00 N·m (left), -6.00 N·m (right)"),
        "{stdout}"
    );
    let (header, rows) = read_csv(&dir.path().join("out/processed.csv"));
    let crank = header.iter().position(|h| h == "crankshaftTorque").unwrap();
    // 5 s: four seconds after the step, the zero-phase filter has settled.
    assert!(
        (rows[500][crank] - 250.0).abs() < 0.01,
        "{}",
        rows[500][crank]
    );
}

#[test]
fn a_cosimulation_stop_row_of_nan_is_held_not_refused() {
    let dir = vehicle_dir();
    let log = dir.path().join("cosim.csv");
    write_log(&log, 400, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    // `crankcheck cosim` ends an interrupted run with a row of NaN at the stop time.
    let mut text = std::fs::read_to_string(&log).unwrap();
    text.push_str("4,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN,NaN\n");
    std::fs::write(&log, text).unwrap();
    let (code, stdout, stderr) = verify_no_plots("cosim.csv", dir.path());
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    let (header, rows) = read_csv(&dir.path().join("out/processed.csv"));
    assert_eq!(rows.len(), 401);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let last = &rows[400];
    assert_eq!(last[col("inputValid")], 0.0);
    assert_eq!(last[col("evaluationValid")], 0.0);
    assert_eq!(rows[399][col("inputValid")], 1.0);
}

#[test]
fn quoted_crlf_and_exponent_logs_give_the_same_processed_csv() {
    // One log three ways: plain decimals; every cell quoted with CRLF line ends (read by the
    // csv reader); every number in exponent notation (read by `str::parse`). The cells hold
    // the same `f64` values, so `processed.csv` must be the same byte for byte.
    let dir = vehicle_dir();
    let plain = dir.path().join("plain.csv");
    write_log(&plain, 600, 1500.0, 500.0, |_| 300.0, |_| 300.0);
    let text = std::fs::read_to_string(&plain).unwrap();
    let quoted: String = text
        .lines()
        .map(|line| {
            let cells: Vec<String> = line.split(',').map(|c| format!("\"{c}\"")).collect();
            cells.join(",") + "\r\n"
        })
        .collect();
    std::fs::write(dir.path().join("quoted.csv"), quoted).unwrap();
    let mut lines = text.lines();
    let mut exponent = format!("{}\n", lines.next().unwrap());
    for line in lines {
        let cells: Vec<String> = line
            .split(',')
            .map(|c| format!("{:e}", c.parse::<f64>().unwrap()))
            .collect();
        exponent.push_str(&(cells.join(",") + "\n"));
    }
    std::fs::write(dir.path().join("exponent.csv"), exponent).unwrap();
    let mut outputs = Vec::new();
    for log in ["plain.csv", "quoted.csv", "exponent.csv"] {
        let (code, stdout, stderr) = verify_no_plots(log, dir.path());
        assert_eq!(code, 0, "{log}: {stdout}\n{stderr}");
        outputs.push(std::fs::read(dir.path().join("out/processed.csv")).unwrap());
    }
    assert!(outputs[0].len() > 500 * 20);
    assert!(outputs[1] == outputs[0], "the quoted CRLF log differs");
    assert!(outputs[2] == outputs[0], "the exponent log differs");
}

/// Runs `crankcheck args` in `cwd`, failing the test if it has not ended within 60 s (a read
/// that waits on a FIFO would never end).
fn run_bounded(args: &[&str], cwd: &Path) -> (i32, String) {
    let mut child = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status;
        }
        if start.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().expect("kill");
            panic!("crankcheck {args:?} did not end: it waits on its input");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().expect("piped"), &mut stderr)
        .expect("stderr");
    (status.code().expect("exited normally"), stderr)
}

#[cfg(unix)]
#[test]
fn only_regular_files_are_read_as_logs_tables_and_vehicles() {
    let dir = vehicle_dir();
    let log = dir.path().join("plateau.csv");
    write_log(&log, 200, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    let mkfifo = |name: &str| {
        let path = dir.path().join(name);
        let _ = std::fs::remove_file(&path);
        let made = Command::new("mkfifo").arg(&path).status().expect("mkfifo");
        assert!(made.success());
    };
    for command in ["verify", "calibrate", "spectrum"] {
        let mut args = vec![command, "/dev/zero", "--vehicle", "vehicle.toml"];
        args.extend(match command {
            "calibrate" => vec!["--out", "residual.csv"],
            "spectrum" => vec!["--signal", "engineSpeed"],
            _ => vec![],
        });
        let (code, stderr) = run_bounded(&args, dir.path());
        assert_eq!(code, 2, "{command}: {stderr}");
        assert!(
            stderr.contains("/dev/zero: not a regular file (a character device)"),
            "{command}: {stderr}"
        );
    }
    mkfifo("fifo.csv");
    let (code, stderr) = run_bounded(
        &["verify", "fifo.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains("fifo.csv: not a regular file (a FIFO)"),
        "{stderr}"
    );
    // A table and the vehicle file as FIFOs.
    mkfifo("pump.csv");
    let (code, stderr) = run_bounded(
        &["verify", "plateau.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains("pump.csv: not a regular file (a FIFO)"),
        "{stderr}"
    );
    mkfifo("vehicle.toml");
    let (code, stderr) = run_bounded(
        &["verify", "plateau.csv", "--vehicle", "vehicle.toml"],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains("vehicle.toml: not a regular file (a FIFO)"),
        "{stderr}"
    );
}

/// Replaces column `column` (0-based) of every data row from `from_line` to `to_line` (file
/// lines, the header is line 1; inclusive) by `value`.
fn overwrite_cells(path: &Path, column: usize, from_line: usize, to_line: usize, value: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    let lines: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let line = i + 1;
            if line >= from_line && line <= to_line {
                let mut cells: Vec<&str> = l.split(',').collect();
                cells[column] = value;
                cells.join(",")
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(path, lines.join("\n") + "\n").unwrap();
}

#[test]
fn low_torque_cruise_is_judged_against_the_absolute_floor() {
    let dir = vehicle_dir();
    // Truth 20 N·m, ECM 23 N·m: −3 N·m = −13 % of 23, outside ±5 % (1.15 N·m) but inside the
    // 5 N·m floor: pass. ECM 26 N·m: −6 N·m, outside the floor too: fail.
    write_log(
        &dir.path().join("low.csv"),
        400,
        2000.0,
        0.0,
        |_| 20.0,
        |_| 23.0,
    );
    let (code, stdout, stderr) = verify_no_plots("low.csv", dir.path());
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(
        stdout.contains("PASS: 0 of 1 plateaus outside ±5.0 % of the reference, at least ±5.0 N·m"),
        "{stdout}"
    );
    let report = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(
        report.contains("| band | ±5.0 % of the reference, at least ±5.0 N·m |"),
        "{report}"
    );
    write_log(
        &dir.path().join("low6.csv"),
        400,
        2000.0,
        0.0,
        |_| 20.0,
        |_| 26.0,
    );
    let (code, stdout, _) = verify_no_plots("low6.csv", dir.path());
    assert_eq!(code, 1, "{stdout}");
    assert!(stdout.contains("-6.00"), "{stdout}");
    // Without the floor (tolerance_absolute_Nm = 0) the −3 N·m case fails.
    let text = VEHICLE_TOML.replace(
        "[tables]",
        "[comparison]\ntolerance_absolute_Nm = 0.0\n\n[tables]",
    );
    std::fs::write(dir.path().join("vehicle.toml"), text).unwrap();
    let (code, stdout, _) = verify_no_plots("low.csv", dir.path());
    assert_eq!(code, 1, "{stdout}");
    let text = VEHICLE_TOML.replace(
        "[tables]",
        "[comparison]\ntolerance_absolute_Nm = -1.0\n\n[tables]",
    );
    std::fs::write(dir.path().join("vehicle.toml"), text).unwrap();
    let (code, _, stderr) = verify_no_plots("low.csv", dir.path());
    assert_eq!(code, 2);
    assert!(
        stderr.contains("comparison.tolerance_absolute_Nm"),
        "{stderr}"
    );
}

#[test]
fn a_dead_wheel_sensor_is_not_evaluable_never_an_ecm_fault() {
    let dir = vehicle_dir();
    let log = dir.path().join("dead.csv");
    write_log(&log, 400, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    // The left wheel sensor delivers nothing (empty cells → NaN) on every row.
    overwrite_cells(&log, 1, 2, 401, "NaN");
    let (code, stdout, stderr) = verify_no_plots("dead.csv", dir.path());
    assert_eq!(code, 2, "{stdout}\n{stderr}");
    assert!(!stdout.contains("FAIL"), "{stdout}");
    assert!(stdout.contains("NOT EVALUABLE"), "{stdout}");
    assert!(
        stdout.contains("wheelTorqueLeft (column `TqL`) is dead: all 400 samples are invalid"),
        "{stdout}"
    );
    assert!(stdout.contains(", 0 evaluated"), "{stdout}");
    assert!(stderr.contains("not evaluable"), "{stderr}");
    let report = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(report.contains("**NOT EVALUABLE**"), "{report}");
    // Every row of processed.csv: inputValid 0 and evaluationValid 0.
    let (header, rows) = read_csv(&dir.path().join("out").join("processed.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert!(rows.iter().all(|r| r[col("inputValid")] == 0.0));
    assert!(rows.iter().all(|r| r[col("evaluationValid")] == 0.0));

    // A sensor stuck at one value while the reference torque changes is dead too.
    write_log(
        &log,
        600,
        2500.0,
        0.0,
        |t| 150.0 + 50.0 * (t / 2.0).floor(),
        |t| 150.0 + 50.0 * (t / 2.0).floor(),
    );
    overwrite_cells(&log, 1, 2, 601, "700");
    let (code, stdout, _) = verify_no_plots("dead.csv", dir.path());
    assert_eq!(code, 2, "{stdout}");
    assert!(
        stdout.contains("constant at 700 over the whole log"),
        "{stdout}"
    );
}

#[test]
fn a_reference_dropout_is_reported_and_never_evaluated() {
    let dir = vehicle_dir();
    let log = dir.path().join("drop.csv");
    // 6 s at 250 N·m; the reference is missing from 2.00 to 3.49 s (file lines 202–351).
    write_log(&log, 600, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    overwrite_cells(&log, 9, 202, 351, "NaN");
    let (code, stdout, stderr) = verify_no_plots("drop.csv", dir.path());
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    assert!(
        stdout.contains(
            "invalid inputs (not finite, held, never evaluated): 150 samples (referenceTorque 150)"
        ),
        "{stdout}"
    );
    assert!(stdout.contains("450 evaluated"), "{stdout}");
    assert!(
        stderr.contains(
            "referenceTorque (column `TqRef`): dropout of 1.50 s from 2.00 s (150 invalid samples)"
        ),
        "{stderr}"
    );
    let report = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(report.contains("dropout of 1.50 s from 2.00 s"), "{report}");
    let (header, rows) = read_csv(&dir.path().join("out").join("processed.csv"));
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for (k, r) in rows.iter().enumerate() {
        let invalid = (200..350).contains(&k);
        assert_eq!(r[col("inputValid")] == 0.0, invalid, "row {k}");
        if invalid {
            assert_eq!(r[col("evaluationValid")], 0.0, "row {k}");
        }
    }
    // spectrum refuses the same samples, naming the first one's line.
    let (code, _, stderr) = run(
        &[
            "spectrum",
            "drop.csv",
            "--signal",
            "referenceTorque",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "spec",
        ],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(
        stderr.contains(
            "drop.csv:202: `referenceTorque` has 150 invalid (not finite) samples of 600"
        ),
        "{stderr}"
    );
    assert!(stderr.contains("1.50 s from 2.00 s"), "{stderr}");
}

#[test]
fn verify_refuses_to_overwrite_its_input() {
    let dir = vehicle_dir();
    let d = dir.path().join("d");
    std::fs::create_dir(&d).unwrap();
    write_log(
        &d.join("processed.csv"),
        300,
        2500.0,
        0.0,
        |_| 250.0,
        |_| 250.0,
    );
    let before = std::fs::read(d.join("processed.csv")).unwrap();
    let (code, _, stderr) = run(
        &[
            "verify",
            "d/processed.csv",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "d",
            "--no-plots",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("same file as the input"), "{stderr}");
    assert_eq!(std::fs::read(d.join("processed.csv")).unwrap(), before);
    assert!(!d.join("report.md").exists());
    // A log named like an output in its output folder.
    std::fs::rename(d.join("processed.csv"), d.join("REPORT.md")).unwrap();
    let (code, _, stderr) = run(
        &[
            "verify",
            "d/REPORT.md",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "d",
            "--no-plots",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("d/REPORT.md"), "{stderr}");
    assert_eq!(std::fs::read(d.join("REPORT.md")).unwrap(), before);
    // A table file in the output folder under an output's name: refused as well.
    std::fs::copy(dir.path().join("res.csv"), dir.path().join("processed.csv")).unwrap();
    let text = VEHICLE_TOML.replace("\"res.csv\"", "\"processed.csv\"");
    std::fs::write(dir.path().join("vehicle.toml"), text).unwrap();
    let table = std::fs::read(dir.path().join("processed.csv")).unwrap();
    let (code, _, stderr) = run(
        &[
            "verify",
            "d/REPORT.md",
            "--vehicle",
            "vehicle.toml",
            "--out",
            ".",
            "--no-plots",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("same file as the input"), "{stderr}");
    assert_eq!(
        std::fs::read(dir.path().join("processed.csv")).unwrap(),
        table
    );
}

#[test]
fn batch_output_names_that_differ_only_in_case_are_refused() {
    let dir = vehicle_dir();
    let logs = dir.path().join("logs");
    std::fs::create_dir(&logs).unwrap();
    write_log(&logs.join("a.csv"), 300, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    write_log(&logs.join("a.CSV"), 300, 2500.0, 0.0, |_| 250.0, |_| 270.0);
    let (code, stdout, stderr) = verify_no_plots("logs", dir.path());
    assert_eq!(code, 2, "{stdout}\n{stderr}");
    assert!(
        stderr.contains("a.CSV") && stderr.contains("a.csv"),
        "{stderr}"
    );
    assert!(stderr.contains("would both write to"), "{stderr}");
    assert!(!dir.path().join("out").exists());
}

#[test]
fn a_gear_missing_from_a_loss_table_is_refused_at_load_time() {
    let dir = vehicle_dir();
    write_log(
        &dir.path().join("plateau.csv"),
        300,
        2500.0,
        0.0,
        |_| 250.0,
        |_| 250.0,
    );
    // The gate evaluates gear 4; the tables hold gear 3 only.
    let text = VEHICLE_TOML.replace("[tables]", "[gate]\ngear = 4\n\n[tables]");
    std::fs::write(dir.path().join("vehicle.toml"), text).unwrap();
    let (code, stdout, stderr) = verify_no_plots("plateau.csv", dir.path());
    assert_eq!(code, 2, "{stdout}\n{stderr}");
    assert!(
        stderr.contains("gb.csv: no rows for gear 4, the gate's gear"),
        "{stderr}"
    );
    assert!(stderr.contains("the table holds gears [3]"), "{stderr}");
    assert!(!dir.path().join("out").exists());
    // A gear of the log that the oil pump table lacks: named with its line.
    std::fs::write(dir.path().join("vehicle.toml"), VEHICLE_TOML).unwrap();
    // The gearbox table holds gears 2 and 3 (gear 2 first: the gear axis increases).
    let third = constant_loss_map(GEARBOX_LOSS);
    let (header, rows) = third.split_once('\n').unwrap();
    let second = rows.replace("\n3,", "\n2,").replacen("3,", "2,", 1);
    let gb = format!("{header}\n{second}{rows}");
    std::fs::write(dir.path().join("gb.csv"), gb).unwrap();
    overwrite_cells(&dir.path().join("plateau.csv"), 6, 100, 150, "2");
    let (code, _, stderr) = verify_no_plots("plateau.csv", dir.path());
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("pump.csv: no rows for gear 2, engaged in"),
        "{stderr}"
    );
    assert!(stderr.contains("plateau.csv:100"), "{stderr}");
}

#[test]
fn clamped_samples_are_counted_and_not_judged_by_default() {
    let dir = vehicle_dir();
    // The gearbox table's speed axis ends at 2000 rpm: at 2500 rpm every lookup is clamped.
    let gb = constant_loss_map(GEARBOX_LOSS).replace(",7000,", ",2000,");
    std::fs::write(dir.path().join("gb.csv"), gb).unwrap();
    write_log(
        &dir.path().join("plateau.csv"),
        300,
        2500.0,
        0.0,
        |_| 250.0,
        |_| 250.0,
    );
    let (code, stdout, stderr) = verify_no_plots("plateau.csv", dir.path());
    assert_eq!(code, 1, "{stdout}\n{stderr}");
    assert!(stdout.contains("NO PLATEAU"), "{stdout}");
    assert!(
        stderr.contains("300 evaluated samples have clamped table lookups"),
        "{stderr}"
    );
    assert!(stderr.contains("1 plateaus not judged"), "{stderr}");
    let text = VEHICLE_TOML.replace(
        "[tables]",
        "[comparison]\ninclude_clamped = true\n\n[tables]",
    );
    std::fs::write(dir.path().join("vehicle.toml"), text).unwrap();
    let (code, stdout, stderr) = verify_no_plots("plateau.csv", dir.path());
    assert_eq!(code, 0, "{stdout}\n{stderr}");
    // The plateau table's clamped column: all 300 samples, judged.
    let row = stdout
        .lines()
        .find(|l| l.contains("250.0") && l.contains("pass"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(row.contains(" 300 "), "{row}");
    let report = std::fs::read_to_string(dir.path().join("out/report.md")).unwrap();
    assert!(report.contains("| clamped | fallback |"), "{report}");
}

#[test]
fn calibrate_refuses_a_single_speed_log_and_a_break_outside_the_data() {
    let dir = vehicle_dir();
    // Coasting at a constant 2000 rpm: no speed span to fit a slope on.
    write_log(
        &dir.path().join("flat.csv"),
        1000,
        2000.0,
        0.0,
        |_| -35.0,
        |_| -30.0,
    );
    let (code, stdout, stderr) = run(
        &[
            "calibrate",
            "flat.csv",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "r.csv",
            "--model",
            "line",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{stdout}\n{stderr}");
    assert!(
        stderr.contains("line fit: the samples span 0.0 rpm (2000 to 2000 rpm)"),
        "{stderr}"
    );
    assert!(stderr.contains("at least 200 rpm"), "{stderr}");
    assert!(!dir.path().join("r.csv").exists());
    // A coast-down 4500 → 1800 rpm with the break at 900 rpm: nothing below it.
    let alpha = -150.0 * std::f64::consts::PI / 30.0;
    write_log(
        &dir.path().join("coast.csv"),
        1800,
        4500.0,
        -150.0,
        |_| -35.0 + J_ENGINE * alpha,
        |_| -30.0,
    );
    let (code, _, stderr) = run(
        &[
            "calibrate",
            "coast.csv",
            "--vehicle",
            "vehicle.toml",
            "--out",
            "r.csv",
            "--break-rpm",
            "900",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("break at 900 rpm: 0 samples below it"),
        "{stderr}"
    );
    assert!(!stderr.contains("needs at least 4 samples"), "{stderr}");
}

#[test]
fn a_logger_gap_and_a_time_column_in_ms_are_errors_that_say_where() {
    let dir = vehicle_dir();
    let log = dir.path().join("gap.csv");
    write_log(&log, 600, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    // Rows from file line 302 on are shifted 30 s later: a gap from 2.99 s to 33.00 s.
    let text = std::fs::read_to_string(&log).unwrap();
    let shifted: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 >= 302 {
                let (t, rest) = l.split_once(',').unwrap();
                format!("{},{rest}", t.parse::<f64>().unwrap() + 30.0)
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(&log, shifted.join("\n") + "\n").unwrap();
    let (code, stdout, stderr) = verify_no_plots("gap.csv", dir.path());
    assert_eq!(code, 2, "{stdout}\n{stderr}");
    assert!(
        stderr.contains("gap.csv:302: a logger gap of 30.01 s from 2.99 s to 33 s"),
        "{stderr}"
    );
    assert!(stderr.contains("split the log at this line"), "{stderr}");
    assert!(!dir.path().join("out").exists());
    // The same log with the time in ms but declared in s: the step is named, no 300 digits.
    write_log(&log, 600, 2500.0, 0.0, |_| 250.0, |_| 250.0);
    let text = std::fs::read_to_string(&log).unwrap();
    let ms: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return l.to_string();
            }
            let (t, rest) = l.split_once(',').unwrap();
            format!("{},{rest}", 1000.0 * t.parse::<f64>().unwrap())
        })
        .collect();
    std::fs::write(&log, ms.join("\n") + "\n").unwrap();
    let (code, _, stderr) = verify_no_plots("gap.csv", dir.path());
    assert_eq!(code, 2, "{stderr}");
    assert!(
        stderr.contains("the median time step is 10 s (0.1 Hz)"),
        "{stderr}"
    );
    assert!(stderr.contains("ms declared as s"), "{stderr}");
}
