//! `crankcheck cosim` end to end: signals, negative numbers on the command line, exit codes.
//! The system is the C fixture FMU of the importer's tests (`y = k·u`, `x' = u`).

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use support::{FixtureOptions, build_fixture_fmu};

const BIN: &str = env!("CARGO_BIN_EXE_crankcheck");

/// Starts a long run of the fixture (10⁸ steps) with its temporary folders in `tmp`, sends
/// `signal` once rows are written, and returns the exit code and the output's text.
fn interrupted(dir: &Path, signal: &str) -> (i32, String) {
    let fmu = build_fixture_fmu(dir, "Fixture.fmu", &FixtureOptions::default());
    let tmp = dir.join(format!("tmp-{signal}"));
    std::fs::create_dir(&tmp).unwrap();
    let out = dir.join(format!("{signal}.csv"));
    let child = Command::new(BIN)
        .arg("cosim")
        .arg(&fmu)
        .args(["--stop-time", "10000", "--step", "1e-4", "--quiet", "-o"])
        .arg(&out)
        .env("TMPDIR", &tmp)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    // Wait for more than the first batch of rows to be written.
    while std::fs::metadata(&out).map_or(0, |m| m.len()) < 100_000 {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no rows after 60 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let unpacked = std::fs::read_dir(&tmp).unwrap().count();
    assert_eq!(unpacked, 1, "the FMU is unpacked during the run");
    let killed = Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(killed.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    let left: Vec<_> = std::fs::read_dir(&tmp).unwrap().collect();
    assert!(left.is_empty(), "temporary folders left: {left:?}");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("cancelled after"), "{stdout}");
    (
        output.status.code().expect("exited, not killed"),
        std::fs::read_to_string(&out).unwrap(),
    )
}

/// The rows of an interrupted run: every row complete and in order, the last one the stop
/// marker (`NaN` cells, status −1) one step after the row before it.
fn check_rows(text: &str) {
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines.len() > 100, "{} lines", lines.len());
    let header: Vec<&str> = lines[0].split(',').collect();
    let last: Vec<&str> = lines[lines.len() - 1].split(',').collect();
    assert_eq!(last.len(), header.len());
    assert_eq!(last[last.len() - 1], "-1");
    assert!(
        last[1..last.len() - 1].iter().all(|c| *c == "NaN"),
        "{last:?}"
    );
    let time = |line: &str| line.split(',').next().unwrap().parse::<f64>().unwrap();
    for (n, line) in lines[1..lines.len() - 1].iter().enumerate() {
        assert_eq!(line.split(',').count(), header.len(), "{line}");
        assert!((time(line) - n as f64 * 1e-4).abs() < 1e-9, "{line}");
    }
    let before = time(lines[lines.len() - 2]);
    assert!((time(lines[lines.len() - 1]) - before - 1e-4).abs() < 1e-9);
}

#[test]
fn sigint_and_sigterm_stop_the_run_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let (code, text) = interrupted(dir.path(), "INT");
    assert_eq!(code, 130);
    check_rows(&text);
    let (code, text) = interrupted(dir.path(), "TERM");
    assert_eq!(code, 143);
    check_rows(&text);
}

#[test]
fn negative_numbers_are_values_of_the_time_options() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let out = dir.path().join("out.csv");
    let status = Command::new(BIN)
        .arg("cosim")
        .arg(&fmu)
        .args([
            "--start-time",
            "-1",
            "--stop-time",
            "-0.5",
            "--step",
            "0.25",
            "--record",
            "time",
            "--quiet",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "time,Fixture.time,status\n-1.0,-1.0,0\n-0.75,-0.75,0\n-0.5,-0.5,0\n"
    );
    // A negative step is a value too, refused by the master with the reason.
    let refused = Command::new(BIN)
        .arg("cosim")
        .arg(&fmu)
        .args(["--step", "-0.1", "--quiet", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("need a finite step > 0 s, got -0.1 s") && !stderr.contains("'--"),
        "{stderr}"
    );
}

/// The repository's root (the example vehicle, the model descriptions).
fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// An unpacked "FMU" holding only the DVM's model description: enough for the checks of
/// `--log`, which all come before an FMU is loaded.
fn dvm_description_only(dir: &Path) -> std::path::PathBuf {
    let fmu = dir.join("CrankshaftTorqueDVM");
    std::fs::create_dir(&fmu).unwrap();
    std::fs::copy(
        root().join("modelDescription/CrankshaftTorqueDVM.xml"),
        fmu.join("modelDescription.xml"),
    )
    .unwrap();
    fmu
}

/// The example vehicle with absolute table paths, `edit` applied, written to `dir`.
fn vehicle(dir: &Path, edit: &dyn Fn(String) -> String) -> std::path::PathBuf {
    let folder = root().join("examples/vehicle");
    let mut text = std::fs::read_to_string(folder.join("vehicle.toml")).unwrap();
    for table in [
        "gearbox_loss",
        "oil_pump_loss",
        "converter",
        "residual_loss",
    ] {
        let relative = format!("\"{table}.csv\"");
        let absolute = format!("{:?}", folder.join(format!("{table}.csv")));
        assert!(text.contains(&relative));
        text = text.replace(&relative, &absolute);
    }
    let path = dir.join("vehicle.toml");
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// The first `rows` samples of the example log, the time of each data row `row` (0-based) of
/// `shifts` moved by its `shift_s`.
fn short_log(dir: &Path, rows: usize, shifts: &[(usize, f64)]) -> std::path::PathBuf {
    let text = std::fs::read_to_string(root().join("examples/logs/thesis_3rd_gear.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().take(rows + 1).map(str::to_string).collect();
    for &(row, shift_s) in shifts {
        let line = &mut lines[row + 1];
        let (time, rest) = line.split_once(',').unwrap();
        *line = format!("{},{rest}", time.parse::<f64>().unwrap() + shift_s);
    }
    let path = dir.join("log.csv");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    path
}

/// Runs `crankcheck cosim` with `args`; returns the exit code and stderr.
fn cosim(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let output = Command::new(BIN).arg("cosim").args(args).output().unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn log_replay_refuses_vehicle_keys_the_fmu_has_no_parameter_for() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = dvm_description_only(dir.path());
    let log = short_log(dir.path(), 5, &[]);
    let out = dir.path().join("out.csv");
    // (the key in the message, the replacements that set it)
    let edits: [(&str, &[(&str, &str)]); 3] = [
        (
            "gate.settle_after_shift_s = 1",
            &[("settle_after_shift_s = 0.5", "settle_after_shift_s = 1.0")],
        ),
        (
            "gate.require_lockup_closed = false",
            &[(
                "require_lockup_closed = true",
                "require_lockup_closed = false",
            )],
        ),
        (
            "wheel_sensors.auto_zero_window_s = [0, 1]",
            &[
                ("offset_left_Nm = 0.0", "auto_zero_window_s = [0.0, 1.0]"),
                ("offset_right_Nm = 0.0", ""),
            ],
        ),
    ];
    for (key, replacements) in edits {
        let edit = |mut text: String| {
            for (from, to) in replacements {
                assert!(text.contains(from), "{from}");
                text = text.replace(from, to);
            }
            text
        };
        let vehicle = vehicle(dir.path(), &edit);
        let (code, stderr) = cosim(&[
            fmu.as_os_str(),
            "--log".as_ref(),
            log.as_os_str(),
            "--vehicle".as_ref(),
            vehicle.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(code, Some(2), "{stderr}");
        assert!(
            stderr.contains(key)
                && stderr.contains(&vehicle.display().to_string())
                && stderr.contains("has no parameter"),
            "{key}: {stderr}"
        );
        assert!(!out.exists());
    }
}

#[test]
fn log_replay_refuses_an_uneven_log_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = dvm_description_only(dir.path());
    let log = short_log(dir.path(), 6, &[(3, 0.004), (4, 0.002)]);
    let vehicle = vehicle(dir.path(), &|t| t);
    let out = dir.path().join("out.csv");
    let (code, stderr) = cosim(&[
        fmu.as_os_str(),
        "--log".as_ref(),
        log.as_os_str(),
        "--vehicle".as_ref(),
        vehicle.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    // Steps 0.01, 0.01, 0.014, 0.008, 0.008 s around the unchanged mean 0.01 s: the worst
    // ends at data row 3, line 5.
    let line = format!("{}:5:", log.display());
    assert!(
        stderr.contains(&line) && stderr.contains("evenly sampled"),
        "{stderr}"
    );
    assert!(!out.exists());
}

#[test]
fn log_replay_needs_the_dvm_fmu_and_no_input_files() {
    let dir = tempfile::tempdir().unwrap();
    let fixture = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let log = short_log(dir.path(), 5, &[]);
    let vehicle = vehicle(dir.path(), &|t| t);
    let out = dir.path().join("out.csv");
    let with = |system: &Path, extra: &[&str]| {
        let mut args = vec![
            system.as_os_str(),
            "--log".as_ref(),
            log.as_os_str(),
            "--vehicle".as_ref(),
            vehicle.as_os_str(),
            "-o".as_ref(),
            out.as_os_str(),
        ];
        args.extend(extra.iter().map(|a| std::ffi::OsStr::new(*a)));
        cosim(&args)
    };
    let (code, stderr) = with(&fixture, &[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("this FMU's inputs are [flag, n, u]") && stderr.contains("wheelTorqueLeft"),
        "{stderr}"
    );
    let (code, stderr) = with(&dir.path().join("system.ssd"), &[]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("not a system"), "{stderr}");
    let (code, stderr) = with(&fixture, &["--input", "in.csv"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains("--input") && stderr.contains("--log"),
        "{stderr}"
    );
    let (code, stderr) = cosim(&[fixture.as_os_str(), "--log".as_ref(), log.as_os_str()]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("--vehicle"), "{stderr}");
    assert!(!out.exists());
}
