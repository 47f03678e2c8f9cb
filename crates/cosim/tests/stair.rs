//! A model that ends the run itself, and String inputs and outputs, on the C fixture
//! `crates/fmi2-import/tests/fixtures/stair.c`: it behaves like the Modelica Reference FMU
//! `Stair` (a counter from 1, one more every second; the step reaching t = 9 s returns
//! `fmi2Discard` and `fmi2Terminated` is then true) and answers `greeting = "hello, " + name`.
//! Its interface is `fixtures/stair.xml`.

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

use std::path::{Path, PathBuf};
use std::process::Command;

use crankcheck_cosim::cli::{Algorithm, CosimArgs, run};
use crankcheck_cosim::master::EarlyEnd;
use crankcheck_fmi2_import::Status;

const STAIR_C: &str = include_str!("../../fmi2-import/tests/fixtures/stair.c");

const MODEL_DESCRIPTION: &str = include_str!("../../fmi2-import/tests/fixtures/stair.xml");

/// Compiles the fixture with gcc and packs `dir/Stair.fmu`.
fn stair(dir: &Path) -> PathBuf {
    let source = dir.join("stair.c");
    std::fs::write(&source, STAIR_C).unwrap();
    let library = dir.join("Stair.so");
    let out = Command::new("gcc")
        .args(["-shared", "-fPIC", "-O1", "-Wall", "-o"])
        .arg(&library)
        .arg(&source)
        .arg("-lm")
        .output()
        .expect("gcc must be installed to build the fixture FMU");
    assert!(
        out.status.success(),
        "gcc failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fmu = dir.join("Stair.fmu");
    support::write_zip(
        &fmu,
        &[
            (
                "modelDescription.xml".into(),
                MODEL_DESCRIPTION.as_bytes().to_vec(),
            ),
            (
                "binaries/linux64/Stair.so".into(),
                std::fs::read(library).unwrap(),
            ),
        ],
    );
    fmu
}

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

/// The CSV as records of text cells (read by the `csv` crate, quotes removed).
fn records(path: &Path) -> Vec<Vec<String>> {
    csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap()
        .records()
        .map(|r| r.unwrap().iter().map(str::to_string).collect())
        .collect()
}

#[test]
fn a_model_that_asks_to_terminate_ends_the_run_normally() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = stair(dir.path());
    let out = dir.path().join("out.csv");
    let outcome = run(&args(&fmu, &out)).unwrap();
    assert_eq!(outcome.exit_code, 0, "{}", outcome.summary);
    assert!(outcome.report.stop.is_none());
    let Some(EarlyEnd::Terminated { component, time }) = &outcome.report.end else {
        panic!("{:?}", outcome.report.end);
    };
    assert_eq!(component, "Stair");
    assert!((time - 9.0).abs() < 1e-9, "{time}");
    assert!(
        outcome
            .summary
            .contains("component \"Stair\" ended the run at t = 9")
            && outcome.summary.contains("fmi2Terminated after fmi2Discard"),
        "{}",
        outcome.summary
    );
    let rows = records(&out);
    assert_eq!(
        rows[0],
        ["time", "Stair.counter", "Stair.greeting", "status"]
    );
    // Rows at n·0.2 s for n = 0 … 44 (the step 8.8 → 9 s is the discarded one), then the row
    // at the last successful time 9 s with counter 10, status 2 (fmi2Discard).
    let data = &rows[1..];
    assert_eq!(data.len(), 46);
    for (n, row) in data[..45].iter().enumerate() {
        let t: f64 = row[0].parse().unwrap();
        assert!((t - n as f64 * 0.2).abs() < 1e-9, "{row:?}");
        let counter = 1 + (n as f64 * 0.2 + 1e-9).floor() as i32;
        assert_eq!(row[1], counter.to_string(), "{row:?}");
        assert_eq!(row[2], "hello, world");
        assert_eq!(row[3], "0");
    }
    let last = &data[45];
    assert!((last[0].parse::<f64>().unwrap() - 9.0).abs() < 1e-9);
    assert_eq!(last[1..], ["10", "hello, world", "2"]);
}

#[test]
fn a_discard_without_terminated_still_stops_with_an_error() {
    let dir = tempfile::tempdir().unwrap();
    stair(dir.path());
    let ssd = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="s">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="s" source="Stair.fmu">
        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
          <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
            <ssv:Parameter name="terminates"><ssv:Boolean value="false"/></ssv:Parameter>
          </ssv:Parameters></ssv:ParameterSet>
        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="10"/>
</ssd:SystemStructureDescription>
"#;
    let system = dir.path().join("s.ssd");
    std::fs::write(&system, ssd).unwrap();
    let out = dir.path().join("out.csv");
    let mut a = args(&system, &out);
    a.step = Some(0.5);
    a.record = vec!["s.counter".into()];
    let outcome = run(&a).unwrap();
    assert_eq!(outcome.exit_code, 1, "{}", outcome.summary);
    assert!(outcome.report.end.is_none());
    let stop = outcome.report.stop.as_ref().unwrap();
    assert_eq!(stop.error.status, Status::Discard);
    assert_eq!(stop.time, 8.5);
    // Rows 0 … 8.5 s, then the stop row at 9 s.
    let rows = records(&out);
    assert_eq!(rows.len(), 1 + 18 + 1);
    assert_eq!(rows[18], ["8.5", "9", "0"]);
    assert_eq!(rows[19], ["9.0", "NaN", "2"]);
}

#[test]
fn string_inputs_are_set_and_string_outputs_recorded_as_quoted_cells() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = stair(dir.path());
    let input = dir.path().join("in.csv");
    // The plain variable name of a single FMU, and the component-prefixed one of a second
    // file are both String columns; a text with a comma and quotes is one quoted cell.
    std::fs::write(
        &input,
        "time,name\n0,Ann\n0.5,\"Bo, \"\"the\"\" Builder\"\n",
    )
    .unwrap();
    let out = dir.path().join("out.csv");
    let mut a = args(&fmu, &out);
    a.stop_time = Some(1.0);
    a.step = Some(0.25);
    a.input = vec![input.clone()];
    a.record = vec!["greeting".into(), "name".into()];
    assert_eq!(run(&a).unwrap().exit_code, 0);
    let text = std::fs::read_to_string(&out).unwrap();
    // Row t_{n+1} holds the outputs after the step from t_n with the input of t_n (held).
    assert_eq!(
        text,
        "time,Stair.greeting,Stair.name,status\n\
         0.0,\"hello, Ann\",\"Ann\",0\n\
         0.25,\"hello, Ann\",\"Ann\",0\n\
         0.5,\"hello, Ann\",\"Ann\",0\n\
         0.75,\"hello, Bo, \"\"the\"\" Builder\",\"Bo, \"\"the\"\" Builder\",0\n\
         1.0,\"hello, Bo, \"\"the\"\" Builder\",\"Bo, \"\"the\"\" Builder\",0\n"
    );
    let rows = records(&out);
    assert_eq!(rows[4][1], "hello, Bo, \"the\" Builder");

    // A String output cannot be driven.
    std::fs::write(&input, "time,Stair.greeting\n0,x\n").unwrap();
    let msg = run(&a).unwrap_err().to_string();
    assert!(
        msg.contains("in.csv: column \"Stair.greeting\"") && msg.contains("not a String input"),
        "{msg}"
    );
}
