//! The in-process limit of the demo system, for `benches/compare.py`.
//!
//! ```text
//! system_inproc --stop-time T [--step H] [--repeat N]
//! ```
//!
//! runs the demo system's models as plain Rust calls, with no FMI, no master and no output
//! file, and prints one JSON line with the median wall time over `N` repetitions (default 5)
//! of
//!
//! * `tables_s`: parsing the loss tables the Driveline and the DVM read at initialization
//!   (the CSV texts are made before the clock starts, as the FMUs find them in their
//!   resources);
//! * `plants_s`: the driver scenario, the engine + ECM and the driveline coupled at every
//!   communication point, outputs read and inputs set, as a Jacobi master couples their FMUs
//!   (`crankcheck_plant::coupled::run`, the demo's scenario 1 with the plants' default
//!   parameters, which are the demo system's bindings);
//! * `dvm_s`: the DVM's causal chain (`CausalChain::step`, what `CrankshaftTorqueDVM.fmu`
//!   runs per communication step) over the driveline's measurements of that run.
//!
//! `models_s` = `tables_s` + `plants_s` + `dvm_s` is work every master must have its FMUs do
//! for this system, whatever it costs to load, call and record them: the whole process of
//! `crankcheck cosim` cannot take less. Without `--stop-time` (as under `cargo test` or a
//! plain `cargo bench`) it runs 0.5 s of the scenario once.

mod support;

use std::time::Instant;

use crankcheck::chain::{CausalChain, RawSample, Tables};
use crankcheck::params::ChainParameters;
use crankcheck_plant::coupled;
use crankcheck_plant::driveline::DrivelineParams;
use crankcheck_plant::engine_ecm::EngineEcmParams;
use crankcheck_plant::vehicle_data as vd;

fn measurement(s: &coupled::Sample) -> RawSample {
    let o = &s.outputs;
    RawSample {
        time_s: s.time_s,
        wheel_torque_left_nm: o.wheel_torque_left_nm,
        wheel_torque_right_nm: o.wheel_torque_right_nm,
        engine_speed_rad_s: o.engine_speed_rad_s,
        turbine_speed_rad_s: o.turbine_speed_rad_s,
        gearbox_output_speed_rad_s: o.gearbox_output_speed_rad_s,
        gear: o.gear,
        oil_temperature_k: o.oil_temperature_k,
        lockup_closed: o.lockup_closed,
        reference_torque_nm: s.reference_torque_nm,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut stop: Option<f64> = None;
    let mut step = 0.01;
    let mut repeat = 5usize;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        let mut value = |name: &str| args.next().ok_or(format!("{name} needs a value"));
        match arg.as_str() {
            "--stop-time" => stop = Some(value("--stop-time")?.parse()?),
            "--step" => step = value("--step")?.parse()?,
            "--repeat" => repeat = value("--repeat")?.parse()?,
            _ => {} // `--bench` and the test harness's arguments
        }
    }
    let (stop, repeat) = match stop {
        Some(stop) => (stop, repeat.max(1)),
        None => (0.5, 1),
    };
    let (gearbox, oil_pump) = (vd::gearbox_loss_csv(), vd::oil_pump_loss_csv());
    let (converter, residual) = (vd::converter_csv(), vd::residual_loss_csv());

    let (mut tables_s, mut plants_s, mut dvm_s) = (Vec::new(), Vec::new(), Vec::new());
    let mut checksum = 0.0;
    let mut steps = 0;
    for _ in 0..repeat {
        let t = Instant::now();
        let chain_tables = Tables::from_csv(
            ("gearbox_loss.csv", &gearbox),
            ("oil_pump_loss.csv", &oil_pump),
            ("converter.csv", &converter),
            ("residual_loss.csv", &residual),
        )?;
        tables_s.push(t.elapsed().as_secs_f64());

        let t = Instant::now();
        let samples = coupled::run(
            1,
            EngineEcmParams::default(),
            DrivelineParams::default(),
            step,
            stop,
        )?;
        plants_s.push(t.elapsed().as_secs_f64());

        let t = Instant::now();
        let mut chain = CausalChain::new(ChainParameters::default(), chain_tables)?;
        let mut sum = 0.0;
        for s in &samples {
            let out = chain.step(&measurement(std::hint::black_box(s)))?;
            if out.stages.crankshaft_torque_nm.is_finite() {
                sum += out.stages.crankshaft_torque_nm;
            }
        }
        dvm_s.push(t.elapsed().as_secs_f64());
        checksum = sum;
        steps = samples.len().saturating_sub(1);
    }
    let expected = (stop / step).round() as usize;
    if steps != expected || !checksum.is_finite() {
        return Err(format!(
            "expected {expected} steps with a finite DVM output, got {steps} steps, checksum {checksum}"
        )
        .into());
    }
    let (tables_s, plants_s, dvm_s) = (
        support::median(tables_s),
        support::median(plants_s),
        support::median(dvm_s),
    );
    println!(
        "{{\"steps\": {steps}, \"repeat\": {repeat}, \"tables_s\": {tables_s:e}, \
         \"plants_s\": {plants_s:e}, \"dvm_s\": {dvm_s:e}, \"models_s\": {:e}, \
         \"checksum\": {checksum:e}}}",
        tables_s + plants_s + dvm_s,
    );
    Ok(())
}
