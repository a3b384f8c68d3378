//! Numbers that say what they claim: the path distance is a distance, and a governed run that
//! merely slows down neither scores well on progress nor wins the tuning cost.

use sphere_lab_sim::Simulation;
use sphere_lab_sim::batch::run_one;
use sphere_lab_sim::batch::tune::CostWeights;
use sphere_lab_sim::feasibility::Feasibility;
use sphere_lab_sim::presets::{PRESETS, preset};

/// On every preset, wherever its robot goes (the printed designs leave the path by tens of
/// metres), the distance to the path curve is at most the distance to the path's point at
/// the desired progress.
#[test]
fn the_path_distance_never_exceeds_the_distance_to_a_point_of_the_path() {
    for p in PRESETS {
        let mut s = p.scenario();
        s.duration_secs = s.duration_secs.min(12.0);
        let mut sim = Simulation::new(s).expect("valid");
        let _ = sim.run_to_end();
        for r in sim.records() {
            let bound = (r.position - r.path_pos).norm();
            assert!(
                r.path_distance_m <= bound + 1e-9,
                "{}: {} m from the path but {} m from its point at t = {}",
                p.name,
                r.path_distance_m,
                bound,
                r.t_secs
            );
        }
    }
}

#[test]
fn slowing_down_shows_in_progress_and_costs_in_tuning() {
    let normal = preset("robust-circle").expect("preset");
    let mut crawling = normal.clone();
    crawling.reference.governor.accel_share = 0.01;
    let (a, b) = (run_one(&normal), run_one(&crawling));
    assert!(
        a.metrics.progress_share > 0.8,
        "{}",
        a.metrics.progress_share
    );
    assert!(
        b.metrics.progress_share < 0.3,
        "{}",
        b.metrics.progress_share
    );
    // The crawl's errors are smaller…
    assert!(b.metrics.error_energy_m2s < a.metrics.error_energy_m2s);
    // …but its cost is not.
    let cost = CostWeights::default();
    let duration = normal.duration_secs;
    assert!(
        cost.cost(&b, duration) > cost.cost(&a, duration),
        "{} vs {}",
        cost.cost(&b, duration),
        cost.cost(&a, duration)
    );
    // Without the governor the whole path is covered.
    let clock = run_one(&preset("fig4-7-corrected").expect("preset"));
    assert_eq!(clock.metrics.progress_share, 1.0);
}

/// Every controller × observer × input map × governor on the robust circle either keeps the
/// pendulum down or says before the run why it cannot; and what it says is so.
#[test]
fn every_combination_runs_upright_or_says_why_not() {
    use sphere_lab_sim::control::ControllerKind;
    use sphere_lab_sim::observer::ObserverKind;
    use sphere_lab_sim::params::InputMap;
    let base = preset("robust-circle").expect("preset");
    for law in ControllerKind::ALL {
        for observer in ObserverKind::ALL {
            for map in InputMap::ALL {
                for governor in [false, true] {
                    let mut s = base.clone();
                    s.controller.kind = law;
                    s.observer.kind = observer;
                    s.input_map = map;
                    s.reference.governor.enabled = governor;
                    let mut sim = Simulation::new(s).expect("valid");
                    let reasons = sim.limitations().to_vec();
                    let _ = sim.run_to_end();
                    let m = sim.metrics();
                    let upright = m.completed && m.over_top_count == 0;
                    let what = format!("{law:?} {observer:?} {map:?} governor {governor}");
                    assert!(
                        upright || !reasons.is_empty(),
                        "{what} fails in silence: {m:?}"
                    );
                    assert!(
                        !upright || reasons.is_empty(),
                        "{what} holds but says {reasons:?}"
                    );
                }
            }
        }
    }
}

/// The robust presets' descriptions say what feasibility computes: the clock asks for about
/// 2 m/s² on an axis (the peak per axis, not the whole acceleration), more than the 1.3 m/s²
/// the pendulum holds at its limit.
#[test]
fn the_robust_descriptions_quote_the_demand_and_capacity_feasibility_computes() {
    for name in ["robust-figure-eight", "robust-rounded-square"] {
        let s = preset(name).unwrap();
        let f = Feasibility::of(&s);
        assert!(s.description.contains("about 2 m/s² on an axis"), "{name}");
        assert!(s.description.contains("1.3 m/s²"), "{name}");
        assert!((f.peak_accel_mps2 - 2.0).abs() < 0.1, "{name}: {f:?}");
        assert!((f.capacity_mps2 - 1.3).abs() < 0.05, "{name}: {f:?}");
    }
}
