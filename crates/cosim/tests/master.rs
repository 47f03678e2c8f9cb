//! Master tests on systems of the C fixture FMU (`crates/fmi2-import/tests/fixtures/fixture.c`):
//! `y = k·u` (direct feedthrough), `x(t+h) = x(t) + h·u(t)`; expected values are worked out by
//! hand in each test.

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

use std::path::{Path, PathBuf};

use crankcheck_cosim::cli::{Algorithm, CosimArgs, CosimError, run};
use crankcheck_cosim::ssp::SystemDescription;
use crankcheck_fmi2_import::FmuSource;
use support::{FixtureOptions, build_fixture_fmu, write_zip};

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

struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap()).collect())
            .collect();
        Self { header, rows }
    }

    fn column(&self, name: &str) -> Vec<f64> {
        let i = self
            .header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name} in {:?}", self.header));
        self.rows.iter().map(|r| r[i]).collect()
    }
}

fn assert_close(actual: &[f64], expected: &[f64]) {
    assert_eq!(actual.len(), expected.len(), "{actual:?} vs {expected:?}");
    for (a, e) in actual.iter().zip(expected) {
        assert!((a - e).abs() <= 1e-12, "{actual:?} vs {expected:?}");
    }
}

const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="test">
  <ssd:System name="root">
    <ssd:Elements>
"#;

fn component(name: &str, source: &str, params: &[(&str, f64)]) -> String {
    let mut p = String::new();
    if !params.is_empty() {
        p += "        <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>\n          <ssv:ParameterSet version=\"1.0\" name=\"p\"><ssv:Parameters>\n";
        for (n, v) in params {
            p += &format!(
                "            <ssv:Parameter name=\"{n}\"><ssv:Real value=\"{v}\"/></ssv:Parameter>\n"
            );
        }
        p += "          </ssv:Parameters></ssv:ParameterSet>\n        </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>\n";
    }
    format!(
        "      <ssd:Component name=\"{name}\" source=\"{source}\">\n        <ssd:Connectors>\n          <ssd:Connector name=\"u\" kind=\"input\"><ssc:Real/></ssd:Connector>\n          <ssd:Connector name=\"y\" kind=\"output\"><ssc:Real/></ssd:Connector>\n        </ssd:Connectors>\n{p}      </ssd:Component>\n"
    )
}

fn ssd(components: &str, connections: &str, experiment: &str) -> String {
    format!(
        "{HEAD}{components}    </ssd:Elements>\n    <ssd:Connections>\n{connections}    </ssd:Connections>\n  </ssd:System>\n  {experiment}\n</ssd:SystemStructureDescription>\n"
    )
}

fn fixture(dir: &Path) -> PathBuf {
    build_fixture_fmu(dir, "Fixture.fmu", &FixtureOptions::default())
}

#[test]
fn single_fmu_driven_by_a_csv_ramp() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = fixture(dir.path());
    let input = dir.path().join("in.csv");
    // u(t) = t (linear), n steps from 0 to 5 at t = 0.15 (hold), flag true from t = 0.2.
    std::fs::write(
        &input,
        "time,u,Fixture.n,flag\n0,0,0,0\n0.15,0.15,5,0\n0.2,0.2,5,1\n1,1,5,1\n",
    )
    .unwrap();
    let out = dir.path().join("out.csv");
    let mut a = args(&fmu, &out);
    a.stop_time = Some(0.3);
    a.input = vec![input];
    let outcome = run(&a).unwrap();
    assert_eq!(outcome.exit_code, 0, "{}", outcome.summary);
    let csv = Csv::read(&out);
    assert_eq!(
        csv.header,
        [
            "time",
            "Fixture.y",
            "Fixture.x",
            "Fixture.time",
            "Fixture.steps",
            "Fixture.n2",
            "Fixture.positive",
            "Fixture.notFlag",
            "status"
        ]
    );
    // Step from the FMU's DefaultExperiment (0.1); rows at 0, 0.1, 0.2, 0.3.
    assert_close(&csv.column("time"), &[0.0, 0.1, 0.2, 0.30000000000000004]);
    // Row t_{n+1} holds the outputs after fmi2DoStep(t_n) with u(t_n) = t_n still set:
    // y = 2·t_n; x = h·Σ_{j≤n} t_j; the row t0 has u(t0) = 0 from initialization.
    assert_close(&csv.column("Fixture.y"), &[0.0, 0.0, 0.2, 0.4]);
    assert_close(&csv.column("Fixture.x"), &[0.0, 0.0, 0.01, 0.03]);
    assert_close(
        &csv.column("Fixture.time"),
        &[0.0, 0.1, 0.2, 0.30000000000000004],
    );
    assert_eq!(csv.column("Fixture.steps"), [0.0, 1.0, 2.0, 3.0]);
    // n is held: 0 at t = 0 and 0.1 (the sample at 0.15 is not yet reached), 5 from t = 0.2.
    assert_eq!(csv.column("Fixture.n2"), [0.0, 0.0, 0.0, 10.0]);
    assert_eq!(csv.column("Fixture.notFlag"), [1.0, 1.0, 1.0, 0.0]);
    assert_eq!(csv.column("Fixture.positive"), [0.0, 0.0, 1.0, 1.0]);
    assert_eq!(csv.column("status"), [0.0; 4]);
    assert_eq!(outcome.report.steps, 3);
}

/// `b` is declared before `a` but fed by it, so Gauss–Seidel must step `a` first.
fn two_component_system(dir: &Path, fmu: &str) -> PathBuf {
    let text = ssd(
        &(component("b", fmu, &[("k", 3.0)]) + &component("a", fmu, &[])),
        "      <ssd:Connection startElement=\"a\" startConnector=\"y\" endElement=\"b\" endConnector=\"u\"/>\n",
        "<ssd:DefaultExperiment startTime=\"0\" stopTime=\"0.4\"/>",
    );
    let path = dir.join("two.ssd");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn jacobi_and_gauss_seidel_differ_by_one_step_as_calculated() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path());
    let system = two_component_system(dir.path(), "Fixture.fmu");
    let input = dir.path().join("ramp.csv");
    std::fs::write(&input, "time,a.u\n0,0\n10,10\n").unwrap();

    let mut results = Vec::new();
    for algorithm in [Algorithm::Jacobi, Algorithm::GaussSeidel] {
        let out = dir.path().join(format!("{algorithm:?}.csv"));
        let mut a = args(&system, &out);
        a.step = Some(0.1);
        a.algorithm = algorithm;
        a.input = vec![input.clone()];
        a.record = vec!["a.y".into(), "b.y".into(), "b.x".into()];
        let outcome = run(&a).unwrap();
        assert_eq!(outcome.exit_code, 0);
        assert_eq!(outcome.report.order, ["a", "b"]);
        results.push(Csv::read(&out));
    }
    let (jacobi, gs) = (&results[0], &results[1]);
    assert_eq!(jacobi.header, ["time", "a.y", "b.y", "b.x", "status"]);
    // a.y(t_{n+1}) = 2·u(t_n) = 2·t_n in both.
    assert_close(&jacobi.column("a.y"), &[0.0, 0.0, 0.2, 0.4, 0.6]);
    assert_close(&gs.column("a.y"), &[0.0, 0.0, 0.2, 0.4, 0.6]);
    // Jacobi: b.u in step n = a.y at t_n = 2·t_{n−1} (0 for n = 0); b.y = k·b.u with k = 3
    // from the parameter binding.
    assert_close(&jacobi.column("b.y"), &[0.0, 0.0, 0.0, 0.6, 1.2]);
    // b.x(t_{n+1}) = h·Σ b.u: 0, 0, 0, 0.02, 0.06.
    assert_close(&jacobi.column("b.x"), &[0.0, 0.0, 0.0, 0.02, 0.06]);
    // Gauss–Seidel: a steps first, b.u in step n = a.y at t_{n+1} = 2·t_n.
    assert_close(&gs.column("b.y"), &[0.0, 0.0, 0.6, 1.2, 1.8]);
    assert_close(&gs.column("b.x"), &[0.0, 0.0, 0.02, 0.06, 0.12]);
}

#[test]
fn initialization_propagates_connected_values() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path());
    let system = two_component_system(dir.path(), "Fixture.fmu");
    let input = dir.path().join("const.csv");
    std::fs::write(&input, "time,a.u\n0,1.5\n").unwrap();
    let out = dir.path().join("out.csv");
    let mut a = args(&system, &out);
    a.step = Some(0.1);
    a.stop_time = Some(0.1);
    a.input = vec![input];
    a.record = vec!["b.y".into()];
    run(&a).unwrap();
    // Row t0: a.u = 1.5 → a.y = 3 → b.u = 3 → b.y = 3·3 = 9, set before exitInitializationMode.
    assert_close(&Csv::read(&out).column("b.y"), &[9.0, 9.0]);
}

#[test]
fn fmi2_error_mid_run_keeps_rows_and_marks_the_stop() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path());
    let text = ssd(
        &component("f", "Fixture.fmu", &[("failAt", 0.25)]),
        "",
        "<ssd:DefaultExperiment startTime=\"0\" stopTime=\"1\"/>",
    );
    let system = dir.path().join("failAt.ssd");
    std::fs::write(&system, text).unwrap();
    let out = dir.path().join("failAt.csv");
    let mut a = args(&system, &out);
    a.step = Some(0.1);
    a.record = vec!["f.time".into(), "f.steps".into()];
    let outcome = run(&a).unwrap();
    assert_eq!(outcome.exit_code, 1, "{}", outcome.summary);
    let stop = outcome.report.stop.as_ref().unwrap();
    assert_eq!(stop.error.function, "fmi2DoStep");
    assert_eq!(stop.error.instance, "f");
    assert_eq!(stop.time, 0.2);
    assert!(
        outcome.summary.contains("fmi2DoStep"),
        "{}",
        outcome.summary
    );
    // Steps to 0.1 and 0.2 succeed; the step 0.2 → 0.3 passes 0.25 and fails.
    let csv = Csv::read(&out);
    assert_eq!(csv.rows.len(), 4);
    assert_close(&csv.column("time"), &[0.0, 0.1, 0.2, 0.30000000000000004]);
    let steps = csv.column("f.steps");
    assert_eq!(&steps[..3], [0.0, 1.0, 2.0]);
    assert!(steps[3].is_nan());
    assert_eq!(csv.column("status"), [0.0, 0.0, 0.0, 3.0]);
}

/// The fixture answers `fmi2Discard` with `fmi2Terminated` = true: it asks to end the run,
/// which ends normally with the outputs at its last successful time in the last row.
#[test]
fn fmi2_discard_with_terminated_ends_the_run_normally() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path());
    let text = ssd(
        &component("f", "Fixture.fmu", &[("discardAt", 0.25)]),
        "",
        "<ssd:DefaultExperiment startTime=\"0\" stopTime=\"1\"/>",
    );
    let system = dir.path().join("discardAt.ssd");
    std::fs::write(&system, text).unwrap();
    let out = dir.path().join("discardAt.csv");
    let mut a = args(&system, &out);
    a.step = Some(0.1);
    a.record = vec!["f.time".into(), "f.steps".into()];
    let outcome = run(&a).unwrap();
    assert_eq!(outcome.exit_code, 0, "{}", outcome.summary);
    assert!(outcome.report.stop.is_none());
    assert_eq!(
        outcome.report.end,
        Some(crankcheck_cosim::master::EarlyEnd::Terminated {
            component: "f".into(),
            time: 0.2
        })
    );
    assert!(
        outcome
            .summary
            .contains("component \"f\" ended the run at t = 0.2 s")
            && outcome.summary.contains("fmi2Terminated"),
        "{}",
        outcome.summary
    );
    // Rows 0, 0.1, 0.2, then the row at the fixture's last successful time 0.2 (the step
    // 0.2 → 0.3 was discarded): its outputs read again, status 2.
    let csv = Csv::read(&out);
    assert_eq!(csv.column("time"), [0.0, 0.1, 0.2, 0.2]);
    assert_eq!(csv.column("f.steps"), [0.0, 1.0, 2.0, 2.0]);
    assert_eq!(csv.column("f.time"), [0.0, 0.1, 0.2, 0.2]);
    assert_eq!(csv.column("status"), [0.0, 0.0, 0.0, 2.0]);
}

#[test]
fn ssp_archive_with_resources_runs() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = fixture(dir.path());
    let text = ssd(
        &component("only", "resources/Fixture.fmu", &[("x0", 4.0)]),
        "",
        "<ssd:DefaultExperiment startTime=\"1\" stopTime=\"1.5\"/>",
    );
    let ssp = dir.path().join("sys.ssp");
    write_zip(
        &ssp,
        &[
            ("SystemStructure.ssd".into(), text.into_bytes()),
            ("resources/Fixture.fmu".into(), std::fs::read(fmu).unwrap()),
        ],
    );
    // The FMU is read in place from the archive.
    let system = SystemDescription::open(&ssp).unwrap();
    assert_eq!(
        system.components[0].source,
        FmuSource::Packed {
            archive: ssp.clone(),
            entry: "resources/Fixture.fmu".into()
        }
    );
    let out = dir.path().join("out.csv");
    let mut a = args(&ssp, &out);
    a.step = Some(0.25);
    a.record = vec!["only.x".into(), "only.time".into()];
    run(&a).unwrap();
    let csv = Csv::read(&out);
    // Start time 1 from the DefaultExperiment; x0 = 4 bound, u = 0 so x stays 4.
    assert_eq!(csv.column("time"), [1.0, 1.25, 1.5]);
    assert_eq!(csv.column("only.time"), [1.0, 1.25, 1.5]);
    assert_eq!(csv.column("only.x"), [4.0, 4.0, 4.0]);
}

#[test]
fn ssp_archive_with_a_parameter_file_beside_the_fmu_runs() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = fixture(dir.path());
    // The component binds x0 from a parameter file in the archive, not inline.
    let bound = component("only", "resources/Fixture.fmu", &[]).replace(
        "      </ssd:Component>",
        "        <ssd:ParameterBindings><ssd:ParameterBinding source=\"resources/p.ssv\"/></ssd:ParameterBindings>\n      </ssd:Component>",
    );
    let text = ssd(&bound, "", "");
    let ssv = "<ssv:ParameterSet xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" version=\"1.0\" name=\"p\">\n  <ssv:Parameters><ssv:Parameter name=\"x0\"><ssv:Real value=\"7\"/></ssv:Parameter></ssv:Parameters>\n</ssv:ParameterSet>\n";
    let ssp = dir.path().join("sys.ssp");
    write_zip(
        &ssp,
        &[
            ("SystemStructure.ssd".into(), text.into_bytes()),
            ("resources/p.ssv".into(), ssv.as_bytes().to_vec()),
            ("resources/Fixture.fmu".into(), std::fs::read(fmu).unwrap()),
        ],
    );
    let system = SystemDescription::open(&ssp).unwrap();
    assert!(matches!(
        &system.components[0].source,
        FmuSource::Packed { entry, .. } if entry == "resources/Fixture.fmu"
    ));
    let out = dir.path().join("out.csv");
    let mut a = args(&ssp, &out);
    a.step = Some(0.25);
    a.stop_time = Some(0.5);
    a.record = vec!["only.x".into()];
    run(&a).unwrap();
    assert_eq!(Csv::read(&out).column("only.x"), [7.0, 7.0, 7.0]);
}

#[test]
fn a_previous_longer_result_is_replaced_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = fixture(dir.path());
    let fresh = dir.path().join("fresh.csv");
    let mut a = args(&fmu, &fresh);
    a.stop_time = Some(0.3);
    run(&a).unwrap();
    let expected = std::fs::read(&fresh).unwrap();

    // An existing file, longer than the new result, is emptied first: none of it is left.
    let reused = dir.path().join("reused.csv");
    std::fs::write(&reused, vec![b'x'; 1 << 20]).unwrap();
    a.output = reused.clone();
    run(&a).unwrap();
    assert_eq!(std::fs::read(&reused).unwrap(), expected);

    // Output to a device that cannot be truncated.
    if Path::new("/dev/null").exists() {
        a.output = PathBuf::from("/dev/null");
        assert_eq!(run(&a).unwrap().exit_code, 0);
    }
}

#[test]
fn an_fmu_missing_from_the_archive_is_named_as_an_entry_of_it() {
    let dir = tempfile::tempdir().unwrap();
    let text = ssd(&component("only", "resources/Missing.fmu", &[]), "", "");
    let ssp = dir.path().join("sys.ssp");
    write_zip(&ssp, &[("SystemStructure.ssd".into(), text.into_bytes())]);
    let out = dir.path().join("out.csv");
    let mut a = args(&ssp, &out);
    a.step = Some(0.25);
    let msg = run(&a).unwrap_err().to_string();
    assert!(
        msg.contains("only")
            && msg.contains("sys.ssp: the archive has no file \"resources/Missing.fmu\""),
        "{msg}"
    );
    assert!(!out.exists(), "nothing was computed, no output is left");
}

#[test]
fn bad_systems_are_refused_with_names() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path());
    let out = dir.path().join("out.csv");

    // An input fed by two connections.
    let text = ssd(
        &(component("a", "Fixture.fmu", &[]) + &component("b", "Fixture.fmu", &[])),
        "      <ssd:Connection startElement=\"a\" startConnector=\"y\" endElement=\"b\" endConnector=\"u\"/>\n      <ssd:Connection startElement=\"b\" startConnector=\"y\" endElement=\"b\" endConnector=\"u\"/>\n",
        "",
    );
    let system = dir.path().join("twice.ssd");
    std::fs::write(&system, text).unwrap();
    let err = run(&args(&system, &out)).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("twice.ssd: line") && msg.contains("already fed"),
        "{msg}"
    );
    assert!(!out.exists(), "no empty output file is left behind");

    // Parameter binding for an unknown variable.
    let text = ssd(&component("a", "Fixture.fmu", &[("nope", 1.0)]), "", "");
    let system = dir.path().join("param.ssd");
    std::fs::write(&system, text).unwrap();
    let msg = run(&args(&system, &out)).unwrap_err().to_string();
    assert!(
        msg.contains("param.ssd: line") && msg.contains("no variable \"nope\""),
        "{msg}"
    );

    // A connector declared with another type than the FMU's variable.
    let text = ssd(&component("a", "Fixture.fmu", &[]), "", "").replace(
        "<ssd:Connector name=\"u\" kind=\"input\"><ssc:Real/>",
        "<ssd:Connector name=\"u\" kind=\"input\"><ssc:Integer/>",
    );
    let system = dir.path().join("types.ssd");
    std::fs::write(&system, text).unwrap();
    let msg = run(&args(&system, &out)).unwrap_err().to_string();
    assert!(
        msg.contains("types.ssd: line 9: connector \"u\" of component \"a\"")
            && msg.contains("declared as Integer")
            && msg.contains("is Real"),
        "{msg}"
    );

    // Input column naming an output.
    let fmu = dir.path().join("Fixture.fmu");
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,Fixture.y\n0,1\n").unwrap();
    let mut a = args(&fmu, &out);
    a.input = vec![input];
    let msg = run(&a).unwrap_err().to_string();
    assert!(
        msg.contains("in.csv: column \"Fixture.y\"") && msg.contains("neither an input"),
        "{msg}"
    );

    // A component whose FMU lacks a required function.
    let broken = build_fixture_fmu(
        dir.path(),
        "Broken.fmu",
        &FixtureOptions {
            omit_cancel_step: true,
            ..Default::default()
        },
    );
    let text = ssd(&component("bad", "Broken.fmu", &[]), "", "");
    let system = dir.path().join("broken.ssd");
    std::fs::write(&system, text).unwrap();
    let err = run(&args(&system, &out)).unwrap_err();
    assert!(matches!(err, CosimError::Master(_)));
    let msg = err.to_string();
    assert!(
        msg.contains("component \"bad\"") && msg.contains("fmi2CancelStep"),
        "{msg}"
    );
    assert!(broken.exists());
}

#[test]
fn wrong_guid_is_an_initialization_error() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = build_fixture_fmu(
        dir.path(),
        "Guid.fmu",
        &FixtureOptions {
            xml_guid: Some("{wrong}".into()),
            ..Default::default()
        },
    );
    let out = dir.path().join("out.csv");
    let msg = run(&args(&fmu, &out)).unwrap_err().to_string();
    assert!(
        msg.contains("fmi2Instantiate returned NULL") && msg.contains("{wrong}"),
        "{msg}"
    );
}

#[test]
fn system_connectors_take_csv_columns_and_are_recorded() {
    let dir = tempfile::tempdir().unwrap();
    fixture(dir.path());
    let text = format!(
        "{}{}",
        HEAD.replace(
            "  <ssd:System name=\"root\">\n",
            "  <ssd:System name=\"root\">\n    <ssd:Connectors>\n      <ssd:Connector name=\"drive\" kind=\"input\"><ssc:Real/></ssd:Connector>\n      <ssd:Connector name=\"out\" kind=\"output\"><ssc:Real/></ssd:Connector>\n    </ssd:Connectors>\n",
        ),
        component("a", "Fixture.fmu", &[])
            + "    </ssd:Elements>\n    <ssd:Connections>\n      <ssd:Connection startConnector=\"drive\" endElement=\"a\" endConnector=\"u\"><ssc:LinearTransformation factor=\"2\" offset=\"1\"/></ssd:Connection>\n      <ssd:Connection startElement=\"a\" startConnector=\"y\" endConnector=\"out\"/>\n    </ssd:Connections>\n  </ssd:System>\n  <ssd:DefaultExperiment startTime=\"0\" stopTime=\"0.3\"/>\n</ssd:SystemStructureDescription>\n"
    );
    let system = dir.path().join("ports.ssd");
    std::fs::write(&system, text).unwrap();
    let input = dir.path().join("drive.csv");
    std::fs::write(&input, "time,drive\n0,0\n1,1\n").unwrap();

    let out = dir.path().join("out.csv");
    let mut a = args(&system, &out);
    a.step = Some(0.1);
    a.input = vec![input];
    run(&a).unwrap();
    let csv = Csv::read(&out);
    assert_eq!(csv.header.last().map(String::as_str), Some("status"));
    assert_eq!(csv.header[csv.header.len() - 2], "out");
    // a.u = 2·drive + 1 with drive(t) = t; y = k·u = 2·(2·t_n + 1) in row t_{n+1}, 2 in row t0.
    assert_close(&csv.column("a.y"), &[2.0, 2.0, 2.4, 2.8]);
    assert_eq!(csv.column("out"), csv.column("a.y"));

    // Without a column for it the system input is 0: u = offset = 1, y = 2.
    let out2 = dir.path().join("out2.csv");
    let mut a = args(&system, &out2);
    a.step = Some(0.1);
    a.record = vec!["out".into()];
    run(&a).unwrap();
    let csv = Csv::read(&out2);
    assert_eq!(csv.header, ["time", "out", "status"]);
    assert_eq!(csv.column("out"), [2.0; 4]);
}
