//! The time plots, the XY plot and drawing on it, the phase portraits and compare mode.

use super::*;
use sphere_lab::sim::reference::{PathShape, drawn};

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

/// Draws `points` (fractions of the XY plot's width and height) as one drag with "draw a
/// path" on.
fn draw_on_xy(h: &mut Harness<'_, SphereLabApp>, points: &[(f32, f32)]) {
    h.get_by_label("draw a path").click();
    h.run_steps(2);
    let rect = marked(&h.ctx, "xyPlot");
    assert!(rect.is_positive(), "the XY plot is drawn");
    let at = |(x, y): (f32, f32)| rect.min + egui::vec2(x * rect.width(), y * rect.height());
    h.drag_at(at(points[0]));
    h.run_steps(1);
    for &p in &points[1..] {
        h.hover_at(at(p));
        h.run_steps(1);
    }
    h.drop_at(at(points[points.len() - 1]));
    h.run_steps(2);
}

/// A loop drawn on the XY plot becomes the drawn path the robot follows (a closed stroke,
/// thinned to 64 points, in the plot's metres); an open stroke is followed there and back.
#[test]
fn a_loop_drawn_on_the_xy_plot_becomes_the_path() {
    let mut h = harness(AppOptions::default());
    h.run_steps(3);
    let open: Vec<(f32, f32)> = (0..=10).map(|i| (0.2 + 0.05 * i as f32, 0.5)).collect();
    draw_on_xy(&mut h, &open);
    let there = h.state().session().draft().reference.clone();
    assert_eq!(there.shape, PathShape::Drawn, "{:?}", notice_texts(&h));
    assert_eq!(there.drawn.len(), 2 * 64 - 2, "to the end and back");
    assert_eq!(there.drawn[64], there.drawn[62]);
    assert!(notice_texts(&h).join("\n").contains("there and back"));
    let ring: Vec<(f32, f32)> = (0..=40)
        .map(|i| {
            let a = std::f32::consts::TAU * i as f32 / 40.0;
            (0.5 + 0.25 * a.sin(), 0.5 - 0.25 * a.cos())
        })
        .collect();
    draw_on_xy(&mut h, &ring);
    let draft = h.state().session().draft().clone();
    assert_eq!(
        draft.reference.shape,
        PathShape::Drawn,
        "{:?}",
        notice_texts(&h)
    );
    assert_eq!(draft.reference.drawn.len(), 64);
    assert!(drawn::is_closed(&draft.reference.drawn));
    // The run restarted on it: the desired point goes round the drawn loop.
    let sim = h.state().session().simulation();
    assert_eq!(sim.scenario().reference.drawn, draft.reference.drawn);
    assert!(notice_texts(&h).join("\n").contains("Drew a loop"));
    // The drawing travels in a share link.
    let fragment = sphere_lab::app::share::link::scenario_fragment(&draft, false, None);
    let opened = linked(&fragment);
    assert_eq!(opened.state().session().draft().reference, draft.reference);
}
