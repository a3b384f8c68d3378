//! Throughput of the full closed loop (plant RK4 + observer RK4 + SMC + diagnostics) for the
//! corrected observer-based preset, with the RBF network off and on. One iteration is a
//! whole 20 s run at 1 ms (20 000 steps); criterion reports it as steps per second.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sphere_lab::sim::Simulation;
use sphere_lab::sim::presets::preset;

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop_20s");
    for (label, rbf) in [("rbf_off", false), ("rbf_on", true)] {
        let mut scenario = preset("fig4-7-corrected").expect("preset");
        scenario.observer.rbf.enabled = rbf;
        let steps = (scenario.duration_secs / scenario.dt_secs).round() as u64;
        group.throughput(Throughput::Elements(steps));
        group.bench_function(label, |b| {
            b.iter(|| {
                let mut sim = Simulation::new(scenario.clone()).expect("valid");
                sim.run_to_end().expect("tracks");
                sim.records().len()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
