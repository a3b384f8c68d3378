//! The time plots, the phase portraits and compare mode.

use super::*;

/// With the motor modelled the torque plot shows the demand beside what the motor delivers.
#[test]
fn the_torque_plot_shows_the_motors_demand_beside_its_torque() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    assert!(h.query_by_label_contains("τ_x demanded").is_none());
    h.state_mut()
        .session_mut()
        .load_preset("real-motor")
        .expect("preset");
    h.state_mut().session_mut().advance(2000);
    h.run_steps(3);
    assert!(h.query_by_label_contains("τ_x demanded").is_some());
    // The readout under the timeline gives both at the time shown.
    assert!(h.query_by_label_contains(") (asked (").is_some());
}

/// The fourth plot can show what the controller's model misses beside what the RBF network
/// learned of it; on the slope both are there and the learned one follows.
#[test]
fn the_fourth_plot_shows_what_the_rbf_network_learned() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.state_mut()
        .session_mut()
        .load_preset("real-slope")
        .expect("preset");
    h.state_mut().session_mut().advance(8000);
    h.run_steps(2);
    assert!(h.query_by_label_contains("V₂").is_some());
    h.get_by_label("unmodelled vs learned (RBF)").click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("a_x the model misses").is_some());
    assert!(h.query_by_label_contains("a_y learned (RBF)").is_some());
    assert!(
        h.query_by_label_contains("V₂").is_none(),
        "it replaced the surfaces"
    );
}

fn open_compare(h: &mut Harness<'_, SphereLabApp>) {
    h.get_by_label("Compare variants").click();
    h.run_steps(2);
}

/// A comparison set runs all its variants on one clock; any of them can be edited.
#[test]
fn compare_mode_runs_variants_on_one_clock() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    open_compare(&mut h);
    h.get_by_label("Figs. 10–11 corrected").click();
    h.run_steps(2);
    assert_eq!(h.state().session().variants().len(), 3);
    h.get_by_label("Play").click();
    h.run_steps(20);
    let times: Vec<f64> = h
        .state()
        .session()
        .variants()
        .iter()
        .map(|v| v.1.time())
        .collect();
    assert!(times[0] > 0.1, "{times:?}");
    assert!(
        times.iter().all(|t| (t - times[0]).abs() < 1e-9),
        "one clock: {times:?}"
    );
    assert!(
        h.query_by_label("RMS [m]").is_some(),
        "the metrics table is shown"
    );
    h.get_by_label_contains("B: ").click();
    h.run_steps(2);
    assert_eq!(
        h.state().session().preset_name(),
        Some("fig10-11-smc-corrected")
    );
    assert_eq!(
        h.state().session().simulation().scenario().name,
        "fig10-11-smc-corrected"
    );
}

/// When the edited variant diverges (the printed observer-based design), the others go on.
#[test]
fn a_diverging_variant_stops_alone() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    open_compare(&mut h);
    h.get_by_label("Figs. 10–11 printed").click();
    h.run_steps(2);
    h.state_mut().session_mut().advance(2000);
    let app = h.state();
    let variants = app.session().variants();
    assert!(
        variants[0].1.failure().is_some(),
        "the printed observer-based run diverges by 2 s"
    );
    let others_time = variants[2].1.time();
    assert!(
        others_time > variants[0].1.time(),
        "the others keep going: {others_time}"
    );
}

#[test]
fn phase_portraits_tab_draws() {
    let mut h = wgpu_harness(AppOptions {
        warm_start_secs: 2.0,
        ..AppOptions::default()
    });
    h.run_steps(2);
    h.get_by_label("Phase portraits").click();
    h.run_steps(3);
    h.render().unwrap();
    // Both axes' portraits with the SMC's sliding lines (their legends), no 3D view.
    for label in ["S_x = 0: ė = −50 e", "S_y = 0: ė = −50 e"] {
        assert!(h.query_by_label_contains(label).is_some(), "{label}");
    }
    assert!(
        h.query_by_label("Push").is_none(),
        "the 3D view is not shown"
    );
    h.get_by_label("Live").click();
    h.run_steps(2);
    assert!(h.query_by_label("Push").is_some());
}
