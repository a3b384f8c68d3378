//! Throughput of a parameter sweep: the 20 × 20 grid of 20 s runs (λ × k, 8 M steps at 1 ms)
//! of the corrected observer-based SMC on two threads, with the RBF network off and on.
//! One iteration is the whole sweep; criterion reports it as simulation steps per second.

use std::sync::atomic::{AtomicBool, AtomicUsize};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sphere_lab::sim::batch::sweep::{Axis, SweepSpec};
use sphere_lab::sim::batch::{Metric, SPEC_VERSION, run_all};
use sphere_lab::sim::presets::preset;

fn spec(rbf: bool) -> SweepSpec {
    let mut base = preset("fig4-7-corrected").expect("preset");
    base.observer.rbf.enabled = rbf;
    SweepSpec {
        version: SPEC_VERSION,
        base,
        x: Axis {
            param: "controller.smc.lambda".into(),
            min: 10.0,
            max: 90.0,
            steps: 20,
        },
        y: Axis {
            param: "controller.smc.k".into(),
            min: 0.0,
            max: 1.0,
            steps: 20,
        },
        metric: Metric::RmsError,
        duration_secs: 20.0,
    }
}

fn sweep(c: &mut Criterion) {
    let mut group = c.benchmark_group("sweep_20x20_20s_2_threads");
    group.sample_size(10);
    for (label, rbf) in [("rbf_off", false), ("rbf_on", true)] {
        let spec = spec(rbf);
        let jobs = spec.jobs().expect("valid sweep");
        group.throughput(Throughput::Elements(spec.total_steps()));
        group.bench_function(label, |b| {
            b.iter(|| {
                let results = run_all(&jobs, 2, &AtomicBool::new(false), &AtomicUsize::new(0));
                assert!(
                    results
                        .iter()
                        .all(|r| r.as_ref().is_some_and(|r| r.metrics.completed))
                );
                results.len()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, sweep);
criterion_main!(benches);
