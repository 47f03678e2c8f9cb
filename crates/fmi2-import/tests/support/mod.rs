//! Builds the C fixture FMU (`fixtures/fixture.c`) for tests, with gcc.
//!
//! Shared with the master's tests through `#[path]`.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

pub const FIXTURE_C: &str = include_str!("../fixtures/fixture.c");
pub const FIXTURE_GUID: &str = "{8c4e810f-3df3-4a00-8276-176fa3c9f000}";

/// Variations of the fixture FMU.
#[derive(Debug, Clone, Default)]
pub struct FixtureOptions {
    /// Leave `fmi2CancelStep` out of the shared library.
    pub omit_cancel_step: bool,
    /// Put vendor annotations, `<Annotations>` in variables and unknown attributes into the XML.
    pub vendor_annotations: bool,
    /// GUID written into the XML (default: the one compiled into the binary).
    pub xml_guid: Option<String>,
    /// Extra entries `(name, contents)` added to the archive as they are.
    pub extra_entries: Vec<(String, Vec<u8>)>,
}

fn variable(
    name: &str,
    vr: u32,
    causality: &str,
    variability: &str,
    type_element: &str,
    vendor: bool,
) -> String {
    let (extra_attr, annotations) = if vendor {
        (
            " vendorTool:hidden=\"false\" xmlns:vendorTool=\"urn:vendor\"",
            "\n      <Annotations><Tool name=\"VendorTool\"><Widget kind=\"slider\" min=\"0\"/></Tool></Annotations>",
        )
    } else {
        ("", "")
    };
    format!(
        "    <ScalarVariable{extra_attr} name=\"{name}\" valueReference=\"{vr}\" causality=\"{causality}\" variability=\"{variability}\">\n      {type_element}{annotations}\n    </ScalarVariable>\n"
    )
}

/// The fixture's modelDescription.xml.
pub fn model_description(options: &FixtureOptions) -> String {
    let v = options.vendor_annotations;
    let guid = options.xml_guid.as_deref().unwrap_or(FIXTURE_GUID);
    let mut vars = String::new();
    vars += &variable("u", 0, "input", "continuous", "<Real start=\"0\"/>", v);
    vars += &variable("k", 1, "parameter", "tunable", "<Real start=\"2\"/>", v);
    vars += &variable("y", 2, "output", "continuous", "<Real/>", v);
    vars += &variable("x", 3, "output", "continuous", "<Real/>", v);
    vars += &variable("x0", 4, "parameter", "fixed", "<Real start=\"0\"/>", v);
    vars += &variable(
        "failAt",
        5,
        "parameter",
        "fixed",
        "<Real start=\"1e300\"/>",
        v,
    );
    vars += &variable(
        "discardAt",
        6,
        "parameter",
        "fixed",
        "<Real start=\"1e300\"/>",
        v,
    );
    vars += &variable("time", 7, "output", "continuous", "<Real/>", v);
    vars += &variable("steps", 0, "output", "discrete", "<Integer/>", v);
    vars += &variable("n", 1, "input", "discrete", "<Integer start=\"0\"/>", v);
    vars += &variable("n2", 2, "output", "discrete", "<Integer/>", v);
    vars += &variable("positive", 0, "output", "discrete", "<Boolean/>", v);
    vars += &variable(
        "flag",
        1,
        "input",
        "discrete",
        "<Boolean start=\"false\"/>",
        v,
    );
    vars += &variable("notFlag", 2, "output", "discrete", "<Boolean/>", v);
    vars += &variable(
        "label",
        0,
        "parameter",
        "fixed",
        "<String start=\"fixture\"/>",
        v,
    );
    let vendor_block = if v {
        "  <VendorAnnotations>\n    <Tool name=\"VendorTool\"><Settings mode=\"fast\"><Nested/></Settings></Tool>\n  </VendorAnnotations>\n"
    } else {
        ""
    };
    let root_extra = if v { " vendorBuild=\"1234\"" } else { "" };
    let cs_extra = if v { " vendorFastPath=\"true\"" } else { "" };
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription{root_extra} fmiVersion="2.0" modelName="Fixture" guid="{guid}" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Fixture"{cs_extra} canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions><Unit name="s"><BaseUnit s="1"/></Unit></UnitDefinitions>
{vendor_block}  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>
  <ModelVariables>
{vars}  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="1 2"/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="11" dependencies="10"/>
      <Unknown index="12" dependencies="1 2"/>
      <Unknown index="14" dependencies="13"/>
    </Outputs>
  </ModelStructure>
</fmiModelDescription>
"#
    )
}

/// Compiles the fixture's shared library into `dir` and returns its path.
pub fn compile_library(dir: &Path, options: &FixtureOptions) -> PathBuf {
    let source = dir.join("fixture.c");
    std::fs::write(&source, FIXTURE_C).unwrap();
    let library = dir.join("Fixture.so");
    let mut cmd = Command::new("gcc");
    cmd.args(["-shared", "-fPIC", "-O1", "-Wall", "-o"])
        .arg(&library)
        .arg(&source);
    if options.omit_cancel_step {
        cmd.arg("-DOMIT_SYMBOL_CANCEL_STEP");
    }
    cmd.arg("-lm");
    let out = cmd
        .output()
        .expect("gcc must be installed to build the fixture FMU");
    assert!(
        out.status.success(),
        "gcc failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    library
}

/// Writes a zip archive with the given entries.
pub fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    let opts = zip::write::SimpleFileOptions::default();
    for (name, data) in entries {
        zip.start_file(name.as_str(), opts).unwrap();
        zip.write_all(data).unwrap();
    }
    zip.finish().unwrap();
}

/// Builds `dir/<file_name>` (an `.fmu`) and returns its path.
pub fn build_fixture_fmu(dir: &Path, file_name: &str, options: &FixtureOptions) -> PathBuf {
    let build = dir.join(format!("build-{file_name}"));
    std::fs::create_dir_all(&build).unwrap();
    let library = compile_library(&build, options);
    let mut entries = vec![
        (
            "modelDescription.xml".to_string(),
            model_description(options).into_bytes(),
        ),
        (
            "binaries/linux64/Fixture.so".to_string(),
            std::fs::read(library).unwrap(),
        ),
        ("resources/data.txt".to_string(), b"resource\n".to_vec()),
    ];
    entries.extend(options.extra_entries.iter().cloned());
    let fmu = dir.join(file_name);
    write_zip(&fmu, &entries);
    fmu
}

/// Lays out an unpacked FMU folder `dir/<name>` with the given model description and shared
/// library bytes (as `binaries/linux64/Fixture.so`) and returns its path.
pub fn fixture_folder(dir: &Path, name: &str, model_description: &str, library: &[u8]) -> PathBuf {
    let root = dir.join(name);
    std::fs::create_dir_all(root.join("binaries/linux64")).unwrap();
    std::fs::create_dir_all(root.join("resources")).unwrap();
    std::fs::write(root.join("modelDescription.xml"), model_description).unwrap();
    std::fs::write(root.join("binaries/linux64/Fixture.so"), library).unwrap();
    root
}

/// Overwrites the uncompressed size that the zip file `zip` declares for `entry`, in the
/// central directory and in the local header alike, with `size` (below 4 GiB: no zip64).
pub fn patch_declared_size(zip: &mut [u8], entry: &str, size: u32) {
    let name = entry.as_bytes();
    let mut patched = 0;
    let u16_at = |b: &[u8], at: usize| usize::from(u16::from_le_bytes([b[at], b[at + 1]]));
    let mut at = 0;
    while let Some(found) = zip[at..].windows(4).position(|w| w == b"PK\x01\x02") {
        let central = at + found;
        let name_len = u16_at(zip, central + 28);
        if zip.get(central + 46..central + 46 + name_len) == Some(name) {
            let local = u32::from_le_bytes(zip[central + 42..central + 46].try_into().unwrap());
            let local = local as usize;
            assert_eq!(&zip[local..local + 4], b"PK\x03\x04");
            zip[central + 24..central + 28].copy_from_slice(&size.to_le_bytes());
            zip[local + 22..local + 26].copy_from_slice(&size.to_le_bytes());
            patched += 1;
        }
        at = central + 4;
    }
    assert_eq!(
        patched, 1,
        "entry {entry} found once in the central directory"
    );
}

/// Runs the ignored test `name` of the current test binary in a child process, with `TMPDIR`
/// set to `tmp` and the extra environment `envs`; returns its output.
pub fn run_ignored_child(
    name: &str,
    tmp: &Path,
    envs: &[(&str, &std::ffi::OsStr)],
) -> std::process::Output {
    let mut cmd = Command::new(std::env::current_exe().unwrap());
    cmd.args([
        "--ignored",
        "--exact",
        name,
        "--test-threads=1",
        "--nocapture",
    ])
    .env("TMPDIR", tmp);
    for (key, value) in envs {
        cmd.env(key, value);
    }
    cmd.output().unwrap()
}

/// The value of the environment variable `key`, set by the parent test of a child test.
pub fn child_input(key: &str) -> PathBuf {
    std::env::var_os(key)
        .unwrap_or_else(|| panic!("{key} is not set: this test is run by its parent test"))
        .into()
}
