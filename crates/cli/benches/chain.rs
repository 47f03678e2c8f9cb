//! The compensation chain in process, per sample.
//!
//! * `chain/offline_zero_phase`: `run_offline` (zero-phase filtering, central differences,
//!   stages 3–10, comparison) over the example log repeated to 10⁵ samples (1000 s at 100 Hz);
//!   the throughput line is samples per second.
//! * `chain/offline_zero_phase_streamed`: the same through `run_offline_with`, each sample's
//!   outputs handed to a sink that keeps one number (what `crankcheck verify` does, without
//!   collecting a `Vec<ChainOutputs>`).
//! * `chain/offline_causal`: the same signal with causal filtering.
//! * `chain/causal_evaluate_commit`: one `CausalChain::evaluate` + `commit` (what the FMU does
//!   per communication step), cycling over the same signal.
//!
//! `cargo bench -p crankcheck-cli --bench chain`; under `cargo test` each runs once on a short signal.

mod support;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

use crankcheck::chain::{CausalChain, FilterMode, run_offline, run_offline_with};

fn chain(c: &mut Criterion) {
    let n = if support::benchmarking() {
        100_000
    } else {
        2_000
    };
    let (params, tables, samples) = support::example_signal(n);

    let mut group = c.benchmark_group("chain");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(10);
    group.bench_function("offline_zero_phase", |b| {
        b.iter(|| {
            run_offline(&params, &tables, black_box(&samples), FilterMode::ZeroPhase)
                .expect("the example signal runs")
        })
    });
    group.bench_function("offline_zero_phase_streamed", |b| {
        b.iter(|| {
            let mut sum = 0.0;
            let input = black_box(&samples);
            run_offline_with(
                &params,
                &tables,
                input.len(),
                |k| input[k],
                FilterMode::ZeroPhase,
                |_, o| {
                    sum += o.stages.crankshaft_torque_nm;
                    Ok::<(), ()>(())
                },
            )
            .expect("the example signal runs");
            sum
        })
    });
    group.bench_function("offline_causal", |b| {
        b.iter(|| {
            run_offline(&params, &tables, black_box(&samples), FilterMode::Causal)
                .expect("the example signal runs")
        })
    });

    group.throughput(Throughput::Elements(1));
    group.sample_size(30);
    let mut online = CausalChain::new(params.clone(), tables.clone()).expect("valid parameters");
    let mut k = 0usize;
    group.bench_function("causal_evaluate_commit", |b| {
        b.iter(|| {
            // Keep the time strictly increasing across criterion's iterations.
            let mut s = samples[k % n];
            s.time_s = k as f64 * 0.01;
            k += 1;
            let out = online.evaluate(black_box(&s)).expect("a valid sample");
            online.commit().expect("commit after evaluate");
            out.stages.crankshaft_torque_nm
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    targets = chain
}
criterion_main!(benches);
