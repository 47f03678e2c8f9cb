//! The stepping loop does not allocate: a run of 1000 steps makes exactly as many heap
//! allocations as a run of 10 steps (connections, CSV input, Real/Integer/Boolean outputs).
//!
//! This file holds a single test, so the counting allocator sees no other test's allocations.

#[path = "../../fmi2-import/tests/support/mod.rs"]
mod support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use crankcheck_cosim::input::InputTable;
use crankcheck_cosim::master::{Algorithm, RunOptions, SystemSpec, run};
use crankcheck_cosim::ssp::SystemDescription;
use support::{FixtureOptions, build_fixture_fmu};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator and only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_loop_does_not_allocate() {
    let dir = tempfile::tempdir().unwrap();
    build_fixture_fmu(dir.path(), "Fixture.fmu", &FixtureOptions::default());
    let ssd = r#"<?xml version="1.0"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="s">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="a" source="Fixture.fmu"/>
      <ssd:Component name="b" source="Fixture.fmu"/>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>
      <ssd:Connection startElement="a" startConnector="n2" endElement="b" endConnector="n"/>
      <ssd:Connection startElement="a" startConnector="notFlag" endElement="b" endConnector="flag"/>
    </ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;
    let path = dir.path().join("s.ssd");
    std::fs::write(&path, ssd).unwrap();
    let input = dir.path().join("in.csv");
    std::fs::write(&input, "time,a.u,a.n\n0,0,1\n1,1,2\n2,0,3\n").unwrap();
    let system = SystemSpec::from_ssp(&SystemDescription::open(&path).unwrap());
    let table = InputTable::read(&input).unwrap();

    let mut counts = Vec::new();
    for algorithm in [Algorithm::Jacobi, Algorithm::GaussSeidel] {
        for steps in [10u32, 1000] {
            let options = RunOptions {
                start_time: 0.0,
                stop_time: 2.0,
                step: 2.0 / f64::from(steps),
                algorithm,
                record: Vec::new(),
                inputs: vec![table.clone()],
                progress: false,
                logger: Some(std::sync::Arc::new(
                    |_: &crankcheck_fmi2_import::LogRecord<'_>| {},
                )),
            };
            let mut sink = std::io::sink();
            let before = ALLOCATIONS.load(Ordering::Relaxed);
            let report = run(&system, &options, &mut sink, std::path::Path::new("sink")).unwrap();
            let used = ALLOCATIONS.load(Ordering::Relaxed) - before;
            assert_eq!(report.steps, u64::from(steps));
            counts.push(used);
        }
    }
    // The fixture logs one message per instantiation; everything else is set-up.
    assert_eq!(counts[0], counts[1], "Jacobi: {counts:?}");
    assert_eq!(counts[2], counts[3], "Gauss-Seidel: {counts:?}");
}
