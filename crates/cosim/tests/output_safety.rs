//! A run never harms a file it was not asked to write, and start/stop/step problems are named
//! as such: outputs that are inputs are refused, a failed run leaves files it did not create
//! (and anything that is not a regular file) alone, and a step that does not divide the run
//! or is lost in the rounding of the times is refused before any FMU is loaded.

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

use std::path::{Path, PathBuf};

use crankcheck_cosim::cli::{Algorithm, CosimArgs, CosimError, run};
use crankcheck_cosim::master::MasterError;
use support::{FixtureOptions, build_fixture_fmu};

fn args(system: &Path, output: &Path) -> CosimArgs {
    CosimArgs {
        system: system.to_path_buf(),
        stop_time: None,
        start_time: None,
        step: None,
        algorithm: Algorithm::Jacobi,
        output: output.to_path_buf(),
        input: Vec::new(),
        record: Vec::new(),
        quiet: true,
    }
}

/// An FMU that fails to load (it lacks `fmi2CancelStep`).
fn broken(dir: &Path) -> PathBuf {
    build_fixture_fmu(
        dir,
        "Broken.fmu",
        &FixtureOptions {
            omit_cancel_step: true,
            ..Default::default()
        },
    )
}

const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="s">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="a" source="Fixture.fmu">
        <ssd:ParameterBindings><ssd:ParameterBinding source="p.ssv"/></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;

const SSV: &str = "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"p\">\n  <ssv:Parameters><ssv:Parameter name=\"x0\"><ssv:Real value=\"7\"/></ssv:Parameter></ssv:Parameters>\n</ssv:ParameterSet>\n";

#[test]
fn a_failed_run_leaves_an_existing_file_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = broken(dir.path());
    // An empty file the user made, and a previous result.
    for contents in [&b""[..], b"time,status\n0,0\n"] {
        let out = dir.path().join("mine.csv");
        std::fs::write(&out, contents).unwrap();
        let err = run(&args(&fmu, &out)).unwrap_err();
        assert!(err.to_string().contains("fmi2CancelStep"), "{err}");
        assert_eq!(std::fs::read(&out).unwrap(), contents);
    }
    // A file the failed run created itself is not left behind.
    let fresh = dir.path().join("fresh.csv");
    run(&args(&fmu, &fresh)).unwrap_err();
    assert!(!fresh.exists());
}

#[test]
fn a_failed_run_never_removes_a_device_node() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = broken(dir.path());
    // A device node of its own where that is allowed (root), else /dev/null itself.
    let node = dir.path().join("mynull");
    let made = std::process::Command::new("mknod")
        .args(["-m", "666"])
        .arg(&node)
        .args(["c", "1", "3"])
        .status()
        .is_ok_and(|s| s.success());
    let node = if made {
        node
    } else {
        PathBuf::from("/dev/null")
    };
    run(&args(&fmu, &node)).unwrap_err();
    use std::os::unix::fs::FileTypeExt;
    let kind = std::fs::symlink_metadata(&node).unwrap().file_type();
    assert!(
        kind.is_char_device(),
        "{} is gone or changed",
        node.display()
    );
}

#[test]
fn an_output_that_is_an_input_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let system = dir.path().join("s.ssd");
    std::fs::write(&system, SSD).unwrap();
    let ssv = dir.path().join("p.ssv");
    std::fs::write(&ssv, SSV).unwrap();
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,a.u\n0,1\n").unwrap();
    // Another name of the input file (a hard link) is the same file too.
    let link = dir.path().join("link.csv");
    std::fs::hard_link(&input, &link).unwrap();

    let before: Vec<Vec<u8>> = [&system, &ssv, &input, &fmu]
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    for (output, named) in [
        (&system, &system),
        (&ssv, &ssv),
        (&fmu, &fmu),
        (&input, &input),
        (&link, &input),
    ] {
        let mut a = args(&system, output);
        a.input = vec![input.clone()];
        let err = run(&a).unwrap_err();
        assert!(matches!(err, CosimError::SameFile(_)), "{err}");
        let msg = err.to_string();
        assert!(
            msg.contains(&format!(
                "is the same file as the input {}",
                named.display()
            )),
            "{msg}"
        );
    }
    // A single FMU run onto the FMU itself.
    let err = run(&args(&fmu, &fmu)).unwrap_err();
    assert!(matches!(err, CosimError::SameFile(_)), "{err}");
    let after: Vec<Vec<u8>> = [&system, &ssv, &input, &fmu]
        .iter()
        .map(|p| std::fs::read(p).unwrap())
        .collect();
    assert!(before == after, "an input was changed");

    // A different output runs (the parameter file sets x0 = 7).
    let out = dir.path().join("out.csv");
    let mut a = args(&system, &out);
    a.record = vec!["a.x".into()];
    a.stop_time = Some(0.2);
    a.step = Some(0.1);
    assert_eq!(run(&a).unwrap().exit_code, 0);
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "time,a.x,status\n0.0,7.0,0\n0.1,7.0,0\n0.2,7.0,0\n"
    );
}

/// The experiment error of a run of the fixture with the given start, stop and step.
fn experiment_error(start: f64, stop: f64, step: f64) -> String {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let out = dir.path().join("out.csv");
    let mut a = args(&fmu, &out);
    a.start_time = Some(start);
    a.stop_time = Some(stop);
    a.step = Some(step);
    let err = run(&a).unwrap_err();
    assert!(
        matches!(err, CosimError::Master(MasterError::Experiment(_))),
        "{err}"
    );
    assert!(!out.exists(), "nothing was computed, no output is left");
    let msg = err.to_string();
    assert!(
        !msg.contains("fmi2") && !msg.contains("instance"),
        "the FMU is blamed: {msg}"
    );
    msg
}

#[test]
fn steps_that_do_not_fit_the_run_are_refused_with_the_reason() {
    // 1 / 0.3 = 3.33 steps: no silent stop at 0.9 s.
    let msg = experiment_error(0.0, 1.0, 0.3);
    assert!(
        msg.contains(
            "the step 0.3 s does not divide the run from 0 s to 1 s (3.3333333333333335 steps)"
        ) && msg.contains("e.g. 0.3333333333333333 s"),
        "{msg}"
    );
    // A step longer than the run: not just the t0 row.
    let msg = experiment_error(0.0, 1.0, 2.0);
    assert!(msg.contains("does not divide the run"), "{msg}");
    // At 1e15 s, f64 numbers are 0.125 s apart: a 0.1 s step cannot be kept.
    let msg = experiment_error(1e15, 1e15 + 1.0, 0.1);
    assert!(
        msg.contains("the step 0.1 s is too small for times around 1.000000000000001e15 s")
            && msg.contains("0.125 s apart"),
        "{msg}"
    );
    // Huge values are printed short, not as 300 digits.
    let msg = experiment_error(0.0, 1e300, 1e-300);
    assert!(msg.contains("1e300") && msg.len() < 300, "{msg}");
    let msg = experiment_error(1.0, 0.5, 0.1);
    assert!(
        msg.contains("start time ≤ the stop time, got start 1 s, stop 0.5 s"),
        "{msg}"
    );
    let msg = experiment_error(0.0, 1.0, -0.1);
    assert!(msg.contains("step > 0 s, got -0.1 s"), "{msg}");
}

#[test]
fn negative_start_times_run() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let out = dir.path().join("out.csv");
    let mut a = args(&fmu, &out);
    a.start_time = Some(-1.0);
    a.stop_time = Some(-0.5);
    a.step = Some(0.25);
    a.record = vec!["time".into()];
    assert_eq!(run(&a).unwrap().exit_code, 0);
    assert_eq!(
        std::fs::read_to_string(&out).unwrap(),
        "time,Fixture.time,status\n-1.0,-1.0,0\n-0.75,-0.75,0\n-0.5,-0.5,0\n"
    );
}
