//! `CrankshaftTorqueDVM.fmu` through the importer, per communication step, beside the same
//! work in process.
//!
//! * `dvm_step/in_process`: `CausalChain::evaluate` + `commit` per sample;
//! * `dvm_step/importer`: what the master does per step for one FMU: `fmi2SetReal` (8 inputs),
//!   `fmi2SetInteger` (gear), `fmi2SetBoolean` (lock-up), `fmi2GetReal` / `fmi2GetInteger` /
//!   `fmi2GetBoolean` of every output, `fmi2DoStep`.
//!
//! One iteration of either covers the example signal once (2·10⁴ samples; the throughput is in
//! samples), so both are timed on the same driving states. The ratio importer / in-process is
//! the harness overhead per FMU step. Needs the packaged
//! FMU (`cargo xtask fmus`); without it the FMU part is skipped with a message.

mod support;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

use crankcheck::chain::CausalChain;
use crankcheck_fmi2_import::model_description::{Causality, VariableType};
use crankcheck_fmi2_import::{Fmu, stderr_logger};

const H: f64 = 0.01;

const REAL_INPUTS: [&str; 7] = [
    "wheelTorqueLeft",
    "wheelTorqueRight",
    "engineSpeed",
    "turbineSpeed",
    "gearboxOutputSpeed",
    "oilTemperature",
    "referenceTorque",
];

fn dvm_step(c: &mut Criterion) {
    let n = if support::benchmarking() { 20_000 } else { 500 };
    let (params, tables, samples) = support::example_signal(n);
    let mut group = c.benchmark_group("dvm_step");
    // Every iteration covers the whole signal once (the cost of a step depends on the driving
    // state: an iteration of single steps would give each criterion sample another part of it).
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(10);

    let mut online = CausalChain::new(params, tables).expect("valid parameters");
    let mut k = 0usize;
    group.bench_function("in_process", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            for _ in 0..n {
                let mut s = samples[k % n];
                s.time_s = k as f64 * H;
                k += 1;
                let out = online.evaluate(black_box(&s)).expect("a valid sample");
                online.commit().expect("commit after evaluate");
                sum += out.stages.crankshaft_torque_nm;
            }
            sum
        })
    });

    if let Some(dir) = support::fmu_dir("dvm_step/importer", &["CrankshaftTorqueDVM"]) {
        let fmu = Fmu::open(&dir.join("CrankshaftTorqueDVM.fmu")).expect("the DVM FMU loads");
        let md = fmu.model_description().clone();
        let vr = |name: &str| {
            md.model_variables
                .iter()
                .find(|v| v.name == name)
                .unwrap_or_else(|| panic!("the DVM FMU has no variable {name}"))
                .value_reference
        };
        let real_in: Vec<u32> = REAL_INPUTS.iter().map(|n| vr(n)).collect();
        let gear_vr = [vr("gear")];
        let lockup_vr = [vr("lockupClosed")];
        let outputs = |kind: VariableType| -> Vec<u32> {
            md.model_variables
                .iter()
                .filter(|v| v.causality == Causality::Output && v.kind == kind)
                .map(|v| v.value_reference)
                .collect()
        };
        let (real_out, int_out, bool_out) = (
            outputs(VariableType::Real),
            outputs(VariableType::Integer),
            outputs(VariableType::Boolean),
        );
        let mut reals = vec![0.0; real_out.len()];
        let mut ints = vec![0; int_out.len()];
        let mut bools = vec![false; bool_out.len()];

        let mut inst = fmu
            .instantiate("dvm", stderr_logger(), false)
            .expect("fmi2Instantiate");
        inst.setup_experiment(None, 0.0, None).expect("setup");
        inst.enter_initialization_mode().expect("enter init");
        inst.exit_initialization_mode().expect("exit init");
        let mut k = 0usize;
        group.bench_function("importer", |b| {
            b.iter(|| {
                let mut sum = 0.0;
                for _ in 0..n {
                    let s = &samples[k % n];
                    let t = k as f64 * H;
                    k += 1;
                    let inputs = [
                        s.wheel_torque_left_nm,
                        s.wheel_torque_right_nm,
                        s.engine_speed_rad_s,
                        s.turbine_speed_rad_s,
                        s.gearbox_output_speed_rad_s,
                        s.oil_temperature_k,
                        s.reference_torque_nm,
                    ];
                    inst.set_real(&real_in, black_box(&inputs))
                        .expect("set real");
                    inst.set_integer(&gear_vr, &[s.gear]).expect("set integer");
                    inst.set_boolean(&lockup_vr, &[s.lockup_closed])
                        .expect("set boolean");
                    inst.get_real(&real_out, &mut reals).expect("get real");
                    inst.get_integer(&int_out, &mut ints).expect("get integer");
                    inst.get_boolean(&bool_out, &mut bools)
                        .expect("get boolean");
                    inst.do_step(t, H).expect("do step");
                    sum += reals[0];
                }
                sum
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    targets = dvm_step
}
criterion_main!(benches);
