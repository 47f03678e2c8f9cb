//! `crankcheck cosim` end to end: signals, negative numbers on the command line, exit codes.
//! The system is the C fixture FMU of the importer's tests (`y = k·u`, `x' = u`).

#[path = "../crates/fmi2-import/tests/support/mod.rs"]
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
