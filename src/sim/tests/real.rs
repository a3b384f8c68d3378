//! The `real-…` presets: the robust design on the motor drive with the floor, the motor, the
//! digital controller and a push of `world.rs` and `hardware.rs`.

use sphere_lab_sim::control::ControllerKind;
use sphere_lab_sim::presets::preset;
use sphere_lab_sim::record::EventKind;
use sphere_lab_sim::{Metrics, Simulation};

fn run(name: &str) -> (Simulation, Metrics) {
    let mut sim = Simulation::new(preset(name).expect("preset")).expect("valid");
    let _ = sim.run_to_end();
    let metrics = sim.metrics();
    (sim, metrics)
}

#[test]
fn the_robust_design_holds_on_each_real_preset() {
    for (name, path_rms_m) in [
        ("real-slope", 0.01),
        ("real-carpet", 0.02),
        ("real-motor", 0.01),
        ("real-digital", 0.01),
        ("real-push", 0.02),
        ("real-robot", 0.02),
    ] {
        let (_, m) = run(name);
        assert!(m.completed && m.over_top_count == 0, "{name}: {m:?}");
        assert!(m.max_tilt_rad < 1.0, "{name}: {}", m.max_tilt_rad);
        assert!(
            m.path_rms_error_m < path_rms_m,
            "{name}: path RMS {} m",
            m.path_rms_error_m
        );
    }
}

/// What the RBF network is for: on a slope the controller's model does not know, it learns
/// the missing pull and the tracking is several times better.
#[test]
fn on_a_slope_the_rbf_network_earns_its_keep() {
    let (_, on) = run("real-slope");
    let (_, off) = run("real-slope-rbf-off");
    assert!(off.over_top_count == 0 && on.over_top_count == 0);
    assert!(
        off.path_rms_error_m > 5.0 * on.path_rms_error_m,
        "on {} m, off {} m",
        on.path_rms_error_m,
        off.path_rms_error_m
    );
}

/// After the push at 8 s the robot is back within 2 cm of the path in under 3 s.
#[test]
fn after_the_push_the_robot_returns_to_the_path() {
    let (sim, _) = run("real-push");
    let records = sim.records();
    let after: Vec<_> = records.iter().filter(|r| r.t_secs >= 8.0).collect();
    let peak = after.iter().map(|r| r.path_distance_m).fold(0.0, f64::max);
    assert!(peak > 0.03, "the push moves the robot: {peak} m");
    let back = after
        .iter()
        .rev()
        .find(|r| r.path_distance_m >= 0.02)
        .map_or(8.0, |r| r.t_secs);
    assert!(back < 11.0, "still 2 cm off at {back} s");
}

/// The RBF network learns the pull the controller's model misses on the slope: its output
/// follows the true unmodelled acceleration (a little of the mismatch between the model and
/// the plant as it moves is left).
#[test]
fn the_rbf_network_learns_the_slopes_pull() {
    let (sim, _) = run("real-slope");
    let window: Vec<_> = sim.records().iter().filter(|r| r.t_secs >= 5.0).collect();
    let rms = |f: &dyn Fn(&sphere_lab_sim::record::StepRecord) -> f64| {
        (window.iter().map(|r| f(r).powi(2)).sum::<f64>() / window.len() as f64).sqrt()
    };
    let truth = rms(&|r| sim.unmodelled_accel(r).norm());
    let miss = rms(&|r| (sim.learned_accel(r) - sim.unmodelled_accel(r)).norm());
    // The slope's pull along the floor, per axis, reaches the shell as about this much.
    assert!(truth > 0.1, "{truth}");
    assert!(
        miss < 0.3 * truth,
        "learned misses by {miss} m/s² of {truth} m/s²"
    );
    let (off, _) = run("real-slope-rbf-off");
    assert!(
        off.records()
            .iter()
            .all(|r| off.learned_accel(r).norm() < 1e-12)
    );
}

/// A push the design cannot catch is said before the run, with when it throws the pendulum
/// over; one it catches, or the `real-push` preset's, is not.
#[test]
fn a_push_that_throws_the_pendulum_over_is_said_before_the_run() {
    use sphere_lab_sim::world::PushConfig;
    let with_push = |impulse_ns: f64| {
        let mut s = preset("robust-circle").unwrap();
        s.world.pushes = vec![PushConfig {
            time_secs: 8.0,
            heading_rad: 0.5,
            impulse_ns,
            duration_secs: 0.1,
        }];
        Simulation::new(s).unwrap()
    };
    let hard = with_push(2.0);
    let said: Vec<_> = hard
        .limitations()
        .iter()
        .filter(|l| l.field == "world.pushes")
        .collect();
    assert_eq!(said.len(), 1, "{:?}", hard.limitations());
    assert!(
        said[0].reason.contains("push at 8 s (2 N·s)"),
        "{}",
        said[0].reason
    );
    // It is what the run does.
    let mut played = with_push(2.0);
    let _ = played.run_to_end();
    assert!(played.metrics().over_top_count > 0);
    for gentle in [
        with_push(0.5),
        Simulation::new(preset("real-push").unwrap()).unwrap(),
    ] {
        assert!(
            gentle
                .limitations()
                .iter()
                .all(|l| l.field != "world.pushes"),
            "{:?}",
            gentle.limitations()
        );
    }
    let (held, m) = run("real-push");
    assert_eq!(m.over_top_count, 0);
    assert!(held.limitations().is_empty(), "{:?}", held.limitations());
}

/// Why `real-slope`'s robot has a pendulum twice the paper's: the paper's robot needs 0.53 of
/// its 0.8 rad tilt just to stand on the 5° floor (falling along one axis), and feasibility
/// says before the run that it cannot follow the circle there; the longer pendulum stands on
/// it at under half the limit.
#[test]
fn the_papers_robot_cannot_follow_the_circle_up_five_degrees() {
    use sphere_lab_sim::capacity::steepest_held_slope;
    use sphere_lab_sim::feasibility::Feasibility;
    use sphere_lab_sim::model::Model;
    let hill = preset("real-slope").unwrap();
    let mut paper = hill.clone();
    paper.plant.pendulum_length_m = preset("robust-circle").unwrap().plant.pendulum_length_m;
    assert_eq!(paper.plant.pendulum_length_m, 0.075);
    // The least tilt that stands on the floor: where the steepest held slope reaches it.
    let standing_tilt = |s: &sphere_lab_sim::Scenario| {
        let model = Model::new(s.plant, s.input_map);
        let (mut lo, mut hi) = (0.0, 1.5);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if steepest_held_slope(&model, mid) < s.world.slope_rad {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    };
    let needs = standing_tilt(&paper);
    assert!(
        (0.52..0.54).contains(&needs),
        "the paper's robot stands at {needs} rad"
    );
    assert!(
        !Feasibility::of(&paper).feasible(),
        "{}",
        Feasibility::of(&paper).summary()
    );
    assert!(standing_tilt(&hill) < 0.4, "{}", standing_tilt(&hill));
    assert!(
        Feasibility::of(&hill).feasible(),
        "{}",
        Feasibility::of(&hill).summary()
    );
}

/// "J near zero" is an event only under a law that divides by `J`: on `real-robot` the tilt
/// cascade's `J` does pass below the threshold and raises nothing, while eq. 52 and the
/// feedback linearization on the same robot raise an event each time it does.
#[test]
fn j_near_zero_is_an_event_only_for_a_law_that_divides_by_j() {
    for kind in ControllerKind::ALL {
        let mut s = preset("real-robot").expect("preset");
        s.controller.kind = kind;
        s.duration_secs = s.duration_secs.min(10.0);
        let j_min = s.controller.safety.j_min;
        let mut sim = Simulation::new(s).expect("valid");
        let _ = sim.run_to_end();
        let near = sim
            .records()
            .iter()
            .filter(|r| r.j.iter().any(|j| j.abs() < j_min))
            .count();
        let events = sim
            .monitor()
            .events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::JNearZero { .. }))
            .count();
        assert!(
            near > 0,
            "{kind:?}: J never came near zero, the test shows nothing"
        );
        if kind.divides_by_j() {
            assert!(
                events > 0,
                "{kind:?}: J came near zero {near} steps, no event"
            );
        } else {
            assert_eq!(
                events, 0,
                "{kind:?}: an event for a law that never divides by J"
            );
        }
    }
}
