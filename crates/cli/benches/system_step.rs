//! The demo system (`examples/thesis/thesis.ssd`: driver, engine + ECM, driveline, DVM) per
//! communication step through the co-simulation master, recording every output to a sink
//! (number formatting included, file I/O excluded).
//!
//! Each iteration is one `crankcheck_cosim::master::run` over 20 s of the scenario (2000 steps
//! of 10 ms); the time counted is the master's stepping loop (`RunReport::loop_time`), so
//! unpacking, loading and initialization are left out. Throughput = communication steps.
//! Needs the packaged FMUs (`cargo xtask fmus`); without them it is skipped with a message.

mod support;

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

use crankcheck_cosim::master::{self, Algorithm, RunOptions, SystemSpec};
use crankcheck_cosim::ssp::SystemDescription;
use crankcheck_fmi2_import::FmuSource;

const H: f64 = 0.01;
const FMUS: [&str; 4] = [
    "DriverScenario",
    "EngineEcm",
    "Driveline",
    "CrankshaftTorqueDVM",
];

fn system_step(c: &mut Criterion) {
    let Some(dir) = support::fmu_dir("system_step", &FMUS) else {
        return;
    };
    let ssd_path = support::root().join("examples/thesis/thesis.ssd");
    let ssd = SystemDescription::open(&ssd_path).expect("the demo system description parses");
    let mut system = SystemSpec::from_ssp(&ssd);
    for component in &mut system.components {
        let file = component
            .fmu
            .shown()
            .file_name()
            .expect("an FMU source names a file")
            .to_owned();
        component.fmu = FmuSource::Path(dir.join(file));
    }
    let stop = if support::benchmarking() { 20.0 } else { 0.1 };
    let steps = (stop / H).round() as u64;

    let mut group = c.benchmark_group("system_step");
    group.throughput(Throughput::Elements(steps));
    group.sample_size(10);
    for (name, algorithm) in [
        ("jacobi", Algorithm::Jacobi),
        ("gauss_seidel", Algorithm::GaussSeidel),
    ] {
        let options = RunOptions {
            start_time: 0.0,
            stop_time: stop,
            step: H,
            algorithm,
            record: Vec::new(),
            inputs: Vec::new(),
            progress: false,
            logger: None,
        };
        group.bench_function(name, |b| {
            b.iter_custom(|iterations| {
                let mut total = Duration::ZERO;
                for _ in 0..iterations {
                    let report = master::run(
                        &system,
                        &options,
                        &mut std::io::sink(),
                        std::path::Path::new("sink"),
                    )
                    .expect("the demo system runs");
                    assert_eq!(
                        report.steps, steps,
                        "the run stopped early: {:?}",
                        report.stop
                    );
                    total += report.loop_time;
                }
                total
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    targets = system_step
}
criterion_main!(benches);
