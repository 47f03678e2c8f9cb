//! The in-process limits of `crankcheck verify`, for `benches/compare.py`.
//!
//! ```text
//! inproc --log LOG.csv [--vehicle vehicle.toml] [--repeat N]
//! ```
//!
//! reads the log once through the vehicle's nomination, then prints one JSON line with the
//! median wall time over `N` repetitions (default 5) of
//!
//! * `tables_s`: reading and parsing the vehicle's four table files (`tables::load`);
//! * `read_s`: reading and converting the nominated CSV columns alone
//!   (`crankcheck_cli::log::read_nominated`);
//! * `chain_s`: the chain over the samples already in memory (`run_offline`, zero-phase), the
//!   per-sample loop `crankcheck verify` runs;
//!
//! and the samples per second of the chain, with the sizes of one input sample and one output
//! sample in memory. Without `--log` (as under `cargo test` or a plain
//! `cargo bench`) it prints how to call it and exits.

mod support;

use std::path::PathBuf;
use std::time::Instant;

use crankcheck::chain::{ChainOutputs, FilterMode, RawSample, run_offline};
use crankcheck_cli::log::read_nominated;
use crankcheck_cli::tables;
use crankcheck_cli::vehicle::{Input, Vehicle};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut log: Option<PathBuf> = None;
    let mut vehicle = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .join("examples/vehicle/vehicle.toml");
    let mut repeat = 5usize;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--log" => log = args.next().map(PathBuf::from),
            "--vehicle" => {
                vehicle = args
                    .next()
                    .map(PathBuf::from)
                    .ok_or("--vehicle needs a path")?
            }
            "--repeat" => repeat = args.next().ok_or("--repeat needs a number")?.parse()?,
            _ => {} // `--bench` and the test harness's arguments
        }
    }
    let Some(log) = log else {
        println!(
            "inproc: give --log LOG.csv [--vehicle vehicle.toml] [--repeat N] (used by benches/compare.py)"
        );
        return Ok(());
    };
    let vehicle = Vehicle::load(&vehicle)?;
    let mut tables_times = Vec::with_capacity(repeat);
    let mut loaded = None;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let l = tables::load(&vehicle.tables)?;
        tables_times.push(t.elapsed().as_secs_f64());
        loaded = Some(l);
    }
    let tables = loaded.ok_or("no repetition")?;

    let mut read = Vec::with_capacity(repeat);
    let mut nominated = None;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let l = read_nominated(&log, &vehicle)?;
        read.push(t.elapsed().as_secs_f64());
        nominated = Some(l);
    }
    let nominated = nominated.ok_or("no repetition")?;
    let (params, _) = nominated.parameters(&vehicle)?;
    let get = |input: Input, k: usize| nominated.get(input)[k];
    let samples: Vec<RawSample> = (0..nominated.len())
        .map(|k| RawSample {
            time_s: nominated.time_s()[k],
            wheel_torque_left_nm: get(Input::WheelTorqueLeft, k),
            wheel_torque_right_nm: get(Input::WheelTorqueRight, k),
            engine_speed_rad_s: get(Input::EngineSpeed, k),
            turbine_speed_rad_s: get(Input::TurbineSpeed, k),
            gearbox_output_speed_rad_s: get(Input::GearboxOutputSpeed, k),
            gear: get(Input::Gear, k) as i32,
            oil_temperature_k: get(Input::OilTemperature, k),
            lockup_closed: get(Input::LockupClosed, k) != 0.0,
            reference_torque_nm: get(Input::ReferenceTorque, k),
        })
        .collect();

    let mut chain = Vec::with_capacity(repeat);
    let mut checksum = 0.0;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let out = run_offline(
            &params,
            &tables,
            std::hint::black_box(&samples),
            FilterMode::ZeroPhase,
        )?;
        chain.push(t.elapsed().as_secs_f64());
        checksum = out
            .iter()
            .map(|o| o.stages.crankshaft_torque_nm)
            .filter(|x| x.is_finite())
            .sum();
    }
    let n = samples.len();
    let (read_s, chain_s) = (support::median(read), support::median(chain));
    let tables_s = support::median(tables_times);
    println!(
        "{{\"samples\": {n}, \"repeat\": {repeat}, \"tables_s\": {tables_s:e}, \"read_s\": {read_s:e}, \"chain_s\": {chain_s:e}, \
         \"chain_samples_per_s\": {:e}, \"checksum\": {checksum:e}, \"bytes_raw_sample\": {}, \
         \"bytes_chain_outputs\": {}}}",
        n as f64 / chain_s,
        std::mem::size_of::<RawSample>(),
        std::mem::size_of::<ChainOutputs>(),
    );
    Ok(())
}
