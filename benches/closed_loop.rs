//! Throughput of the full closed loop (plant RK4 + observer RK4 + controller + diagnostics)
//! for the corrected observer-based preset, with the RBF network off and on, and for the same
//! scenario with the tilt cascade and the speed governor instead of eq. 52 (`robust_*`). One
//! iteration is a whole 20 s run at 1 ms (20 000 steps); criterion reports it as steps per
//! second. `motor-robust-circle` and `real-robot` compare the paper's robot with one on a
//! slope and carpet, pushed, with a limited, lagging motor and late, quantised encoders.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sphere_lab::sim::Simulation;
use sphere_lab::sim::control::ControllerKind;
use sphere_lab::sim::presets::preset;

fn closed_loop(c: &mut Criterion) {
    let mut group = c.benchmark_group("closed_loop_20s");
    let cases = [
        ("rbf_off", false, false),
        ("rbf_on", true, false),
        ("robust_rbf_off", false, true),
        ("robust_rbf_on", true, true),
    ];
    for (label, rbf, robust) in cases {
        let mut scenario = preset("fig4-7-corrected").expect("preset");
        scenario.observer.rbf.enabled = rbf;
        if robust {
            scenario.controller.kind = ControllerKind::TiltCascade;
            scenario.reference.governor.enabled = true;
        }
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
    // The motor drive's robust circle as the paper's ideal robot and as a real one (every
    // effect of `world.rs` and `hardware.rs` on, the controller at every step so that only
    // the plant's and the motor's cost differ).
    for name in ["motor-robust-circle", "real-robot"] {
        let mut scenario = preset(name).expect("preset");
        scenario.sampling.period_secs = 0.0;
        let steps = (scenario.duration_secs / scenario.dt_secs).round() as u64;
        group.throughput(Throughput::Elements(steps));
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut sim = Simulation::new(scenario.clone()).expect("valid");
                sim.run_to_end().expect("holds");
                sim.records().len()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, closed_loop);
criterion_main!(benches);
