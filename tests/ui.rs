//! UI tests with egui_kittest: the real app, driven through its widgets by their labels.
//! Presets load from the panel, play/step/reset work, a gain typed into the panel is used by
//! the running simulation from then on, an invalid value is rejected with the core's message
//! while the app keeps running, and the default layout matches its snapshot.

#![allow(clippy::unwrap_used)] // helpers outside #[test] fns

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use sphere_lab::app::lesson::{self, Class, Quantity};
use sphere_lab::app::platform::Desktop;
use sphere_lab::app::platform::lean::Rendering;
use sphere_lab::app::platform::marks::marked;
use sphere_lab::app::{AppOptions, SphereLabApp};
use sphere_lab::sim::Simulation;
use sphere_lab::sim::feasibility::Feasibility;
use sphere_lab::sim::observer::ObserverKind;
use sphere_lab::sim::observer::paper::paper_error_eigenvalues;
use sphere_lab::sim::params::InputMap;
use sphere_lab::sim::presets::PRESETS;
use sphere_lab::sim::record::{EventKind, StepRecord};

/// The app in a window of `size`, ignoring saved state; with a wgpu render state (lavapipe)
/// when `wgpu`. Drawn full, as on a GPU, unless `options` name a look (lavapipe is a software
/// renderer, on which `auto` draws lean).
fn app(options: AppOptions, size: [f32; 2], wgpu: bool) -> Harness<'static, SphereLabApp> {
    let rendering = match options.rendering {
        Rendering::Auto => Rendering::Full,
        named => named,
    };
    let options = AppOptions {
        fresh: true,
        rendering,
        ..options
    };
    // Frames of 0.1 s of simulated play each (kittest steps 0.25 s by default).
    let builder = Harness::builder().with_size(size).with_step_dt(0.1);
    let builder = if wgpu { builder.wgpu() } else { builder };
    builder.build_eframe(move |cc| SphereLabApp::new(cc, Box::new(Desktop::default()), options))
}

/// The app at 1280 × 800 without a render state.
fn harness(options: AppOptions) -> Harness<'static, SphereLabApp> {
    app(options, [1280.0, 800.0], false)
}

/// The app at 1280 × 800 with a render state.
fn wgpu_harness(options: AppOptions) -> Harness<'static, SphereLabApp> {
    app(options, [1280.0, 800.0], true)
}

/// The app opened with a share-link fragment.
fn linked(fragment: &str) -> Harness<'static, SphereLabApp> {
    harness(AppOptions {
        link: Some(fragment.into()),
        ..AppOptions::default()
    })
}

fn time(h: &Harness<'_, SphereLabApp>) -> f64 {
    h.state().session().simulation().time()
}

#[test]
fn every_preset_loads_from_the_panel() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    for p in PRESETS {
        h.get_by_label("preset").click();
        h.run_steps(2);
        // The list scrolls: bring the entry into view as a user would.
        h.get_by_label(p.title).scroll_to_me();
        h.run_steps(20);
        h.get_by_label(p.title).click();
        h.run_steps(2);
        assert_eq!(h.state().session().preset_name(), Some(p.name));
        assert_eq!(h.state().session().simulation().scenario().name, p.name);
        assert_eq!(time(&h), 0.0);
    }
}

#[test]
fn play_step_and_reset() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Play").click();
    h.run_steps(30);
    assert!(h.state().session().is_playing());
    let t = time(&h);
    assert!(t > 0.2, "30 frames of 1/60 s advance about 0.5 s, got {t}");
    h.get_by_label("Pause").click();
    h.run_steps(2);
    let paused = time(&h);
    h.run_steps(10);
    assert_eq!(time(&h), paused);
    h.get_by_label("+10 ms").click();
    h.run_steps(1);
    assert!((time(&h) - paused - 0.01).abs() < 1e-9);
    h.get_by_label("Reset").click();
    h.run_steps(1);
    assert_eq!(time(&h), 0.0);
    h.key_press(egui::Key::Period);
    h.run_steps(1);
    assert!((time(&h) - 0.001).abs() < 1e-12, "'.' steps 1 ms");
}

fn type_into(h: &mut Harness<'_, SphereLabApp>, label: &str, text: &str) {
    h.get_by_label(label).click();
    h.run_steps(2);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label(label).type_text(text);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
}

#[test]
fn a_gain_typed_in_the_panel_is_used_from_then_on() {
    let mut h = linked("preset=fig4-7-corrected");
    h.run_steps(2);
    h.get_by_label("+100 ms").click();
    h.run_steps(1);
    type_into(&mut h, "λ x", "12");
    let app = h.state();
    assert_eq!(
        app.session().draft().controller.smc.lambda[0],
        12.0,
        "{:?}",
        app.session().field_error()
    );
    assert_eq!(
        app.session().simulation().scenario().controller.smc.lambda[0],
        12.0
    );
    assert!(
        (time(&h) - 0.1).abs() < 1e-9,
        "a gain change does not restart the run"
    );
    // The next steps use λ = 12: S_x = ė_x + 12 e_x.
    h.get_by_label("+10 ms").click();
    h.run_steps(1);
    let r = *h.state().session().simulation().records().last().unwrap();
    let s_expected = r.error_rate.x + 12.0 * (r.position_hat.x - r.reference_pos.x);
    assert!((r.surface.x - s_expected).abs() < 1e-12);
}

#[test]
fn an_invalid_value_is_rejected_with_the_cores_message() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Robot").click();
    h.run_steps(2);
    let before = h.state().session().draft().clone();
    type_into(&mut h, "Ms", "-5");
    let app = h.state();
    let (field, message) = app.session().field_error().cloned().expect("rejected");
    assert_eq!(field, "plant.shell_mass_kg");
    assert!(message.contains("allowed"), "{message}");
    assert_eq!(app.session().draft(), &before, "never applied");
    assert!(
        h.query_by_label_contains("rejected: plant.shell_mass_kg")
            .is_some(),
        "message shown beside the field"
    );
    // Still running.
    h.get_by_label("Play").click();
    h.run_steps(10);
    assert!(time(&h) > 0.0);
}

#[test]
fn a_diverging_run_is_reported_and_the_app_stays_usable() {
    let mut h = linked("preset=fig4-7-printed&play=1");
    // 10 N·m spins the pendulum up until the run stops (about 2 s of simulated time).
    for _ in 0..400 {
        h.run_steps(10);
        if h.state().session().simulation().failure().is_some() {
            break;
        }
        let _ = h.state_mut();
    }
    let app = h.state();
    assert!(
        app.session().simulation().failure().is_some(),
        "still running at {}",
        time(&h)
    );
    assert!(!app.session().is_playing());
    assert!(app.notices().iter().any(|n| n.text.contains("diverged")));
    h.get_by_label("Reset").click();
    h.run_steps(1);
    assert_eq!(time(&h), 0.0);
    assert!(h.state().session().simulation().failure().is_none());
}

#[test]
fn bad_links_load_defaults_with_a_notice() {
    let mut h = linked("scenario=%%%");
    h.run_steps(2);
    let app = h.state();
    assert!(
        app.notices()
            .iter()
            .any(|n| n.text.contains("Link not loaded"))
    );
    assert_eq!(
        app.session().preset_name(),
        Some(sphere_lab::app::DEFAULT_PRESET)
    );
}

#[test]
fn default_layout_snapshot() {
    let mut h = wgpu_harness(AppOptions {
        warm_start_secs: 6.0,
        ..AppOptions::default()
    });
    h.run_steps(4);
    h.snapshot("default_layout");
}

/// The lesson's corrected-design step, paused at its end: card, paragraph and four views.
#[test]
fn lesson_snapshot() {
    let mut h = wgpu_harness(AppOptions {
        link: Some("lesson=why-printed-fails&step=7".into()),
        ..AppOptions::default()
    });
    h.run_steps(2);
    h.key_press(egui::Key::End);
    h.key_press(egui::Key::Space);
    h.run_steps(4);
    assert!(!h.state().session().is_playing());
    h.snapshot("lesson_step_7");
}

#[test]
fn small_window_still_works() {
    let mut h = app(AppOptions::default(), [800.0, 600.0], false);
    h.run_steps(2);
    h.get_by_label("Play").click();
    h.run_steps(20);
    assert!(time(&h) > 0.0);
    h.key_press(egui::Key::H);
    h.run_steps(2);
    assert!(
        h.query_by_label("play / pause").is_some(),
        "help lists the keys"
    );
}

/// The 3D area of the rendered frame.
fn view3d_image(h: &mut Harness<'_, SphereLabApp>) -> image::RgbaImage {
    let rect = h.state().view3d().rect;
    let ppp = h.ctx.pixels_per_point();
    let full = h.render().unwrap();
    let px = |v: f32| (v * ppp).round() as u32;
    image::imageops::crop_imm(
        &full,
        px(rect.min.x),
        px(rect.min.y),
        px(rect.width()),
        px(rect.height()),
    )
    .to_image()
}

/// The 3D view of figs. 10–11 (observer-based SMC, corrected) at t = 3 s, followed by the
/// camera, with the estimate ghost and the torque arrows on.
#[test]
fn view3d_snapshot() {
    let mut h = wgpu_harness(AppOptions {
        link: Some("preset=fig10-11-obs-corrected".into()),
        warm_start_secs: 3.0,
        ..AppOptions::default()
    });
    h.run_steps(2);
    assert!(h.state().view3d().render_stats().is_some());
    h.get_by_label("Follow").click();
    h.get_by_label("Torque").click();
    h.run_steps(1);
    h.remove_cursor();
    h.run_steps(3);
    let image = view3d_image(&mut h);
    egui_kittest::image_snapshot(&image, "view3d_fig10-11_3s");
}

/// Playing changes the 3D view from one frame to the next, and the drawn area is not blank.
#[test]
fn view3d_draws_and_moves() {
    let mut h = wgpu_harness(AppOptions {
        link: Some("preset=fig4-7-corrected&play=1".into()),
        ..AppOptions::default()
    });
    h.run_steps(3);
    let first = view3d_image(&mut h);
    h.run_steps(20);
    let second = view3d_image(&mut h);
    let distinct: std::collections::HashSet<_> = first.pixels().map(|p| p.0).collect();
    assert!(
        distinct.len() > 50,
        "the 3D view looks blank: {} colours",
        distinct.len()
    );
    let changed = first
        .pixels()
        .zip(second.pixels())
        .filter(|(a, b)| a != b)
        .count();
    assert!(changed > 100, "only {changed} pixels changed while playing");
}

#[test]
fn dragging_orbits_and_the_camera_stays_above_the_ground() {
    let mut h = wgpu_harness(AppOptions::default());
    h.run_steps(2);
    let before = *h.state().view3d().camera();
    let centre = h.state().view3d().rect.center();
    h.drag_at(centre);
    h.run_steps(1);
    for i in 1..=10 {
        h.hover_at(centre + egui::vec2(15.0 * i as f32, 40.0 * i as f32));
        h.run_steps(1);
    }
    h.drop_at(centre + egui::vec2(150.0, 400.0));
    h.run_steps(2);
    let after = *h.state().view3d().camera();
    assert_ne!(after.yaw_rad, before.yaw_rad, "a drag turns the camera");
    assert!(
        after.pitch_rad > before.pitch_rad,
        "dragging down raises the eye"
    );
    assert!(after.eye().z > 0.0);
    h.get_by_label("Reset view").click();
    h.run_steps(1);
    assert_eq!(h.state().view3d().camera().pitch_rad, before.pitch_rad);
}

/// The 3D view's Push button pushes the robot now: the push joins the scenario at the
/// instant shown and changes the run from there.
#[test]
fn the_push_button_pushes_the_robot_now() {
    let mut h = wgpu_harness(AppOptions::default());
    h.run_steps(2);
    h.state_mut().session_mut().advance(3000);
    let before = h.state().session().simulation().records()[2500].x;
    h.get_by_label("Push").click();
    h.run_steps(2);
    let pushes = h.state().session().draft().world.pushes.clone();
    assert_eq!(pushes.len(), 1, "{pushes:?}");
    assert!((pushes[0].time_secs - 3.0).abs() < 1e-9, "{pushes:?}");
    let sim = h.state().session().simulation();
    assert!((sim.records()[2500].x - before).amax() < 1e-12);
    h.state_mut().session_mut().advance(500);
    let moved = h
        .state()
        .session()
        .simulation()
        .records()
        .last()
        .map(|r| r.x);
    let mut plain = sphere_lab::sim::Simulation::new(
        sphere_lab::sim::presets::preset("fig4-7-corrected").expect("preset"),
    )
    .expect("valid");
    for _ in 0..3500 {
        let _ = plain.step();
    }
    assert_ne!(moved, plain.records().last().map(|r| r.x));
}

/// A drag from the robot aims a push (the camera stays put): on release the robot is pushed
/// towards the floor point under the pointer, harder the farther it is.
#[test]
fn dragging_from_the_robot_pushes_it_that_way() {
    let mut h = wgpu_harness(AppOptions::default());
    h.run_steps(2);
    h.state_mut().session_mut().advance(2000);
    h.run_steps(2);
    let before = *h.state().view3d().camera();
    let robot = h.state().view3d().robot_at.expect("the robot is drawn");
    let drop = robot + egui::vec2(120.0, 30.0);
    h.drag_at(robot);
    h.run_steps(1);
    for i in 1..=6 {
        h.hover_at(robot + (drop - robot) * (i as f32 / 6.0));
        h.run_steps(1);
    }
    h.drop_at(drop);
    h.run_steps(2);
    assert_eq!(
        *h.state().view3d().camera(),
        before,
        "the drag pushed, it did not orbit"
    );
    let pushes = h.state().session().draft().world.pushes.clone();
    assert_eq!(pushes.len(), 1, "{pushes:?}");
    // Where the drop lands on the floor, seen from the robot, as the camera projects it.
    let rect = h.state().view3d().rect;
    let clip = before.clip_from_world(rect.width() / rect.height());
    let size = glam::vec2(rect.width(), rect.height());
    let at = |p: egui::Pos2| {
        let local = p - rect.min;
        sphere_lab::render::camera::ground_point(clip, glam::vec2(local.x, local.y), size).unwrap()
    };
    let robot_xy = h.state().session().simulation().records()[2000].position;
    let ground = at(drop);
    let (dx, dy) = (
        f64::from(ground.x) - robot_xy.x,
        f64::from(ground.y) - robot_xy.y,
    );
    assert!(
        (pushes[0].heading_rad - dy.atan2(dx)).abs() < 0.05,
        "{pushes:?} vs ({dx}, {dy})"
    );
    assert!(
        (pushes[0].impulse_ns - (2.0 * dx.hypot(dy)).clamp(0.1, 5.0)).abs() < 0.1,
        "{pushes:?}"
    );
    assert!((pushes[0].time_secs - 2.0).abs() < 1e-9);
}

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

/// Without a wgpu render state the view says so and the rest of the app works.
#[test]
fn without_a_render_state_the_view_says_so() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    assert!(h.state().view3d().render_stats().is_none());
    assert!(
        h.query_by_label_contains("3D view unavailable").is_some(),
        "the view explains why it is empty"
    );
    h.get_by_label("Play").click();
    h.run_steps(10);
    assert!(time(&h) > 0.0);
}

/// Frames at one size reuse the view's target; a new size makes one new target.
#[test]
fn the_target_is_made_once_per_size() {
    use std::sync::atomic::Ordering;
    let mut h = wgpu_harness(AppOptions {
        play: true,
        ..AppOptions::default()
    });
    let made = |h: &Harness<'_, SphereLabApp>| {
        h.state()
            .view3d()
            .render_stats()
            .unwrap()
            .targets_made
            .load(Ordering::Relaxed)
    };
    for _ in 0..5 {
        h.run_steps(1);
        h.render().unwrap();
    }
    assert_eq!(made(&h), 1);
    h.set_size(egui::vec2(1000.0, 700.0));
    for _ in 0..5 {
        h.run_steps(1);
        h.render().unwrap();
    }
    assert_eq!(made(&h), 2);
}

/// Any window size draws without panicking; a zero-sized window runs its frames (the test
/// renderer itself cannot make a 0 × 0 image, so that one is not rendered).
#[test]
fn any_size_renders() {
    let mut h = wgpu_harness(AppOptions {
        play: true,
        ..AppOptions::default()
    });
    for size in [
        [0.0, 0.0],
        [1.0, 1.0],
        [300.0, 2000.0],
        [2000.0, 90.0],
        [1280.0, 800.0],
    ] {
        h.set_size(egui::Vec2::from(size));
        h.run_steps(2);
        if size[0] > 0.0 {
            h.render().unwrap();
        }
    }
    assert!(time(&h) > 0.0);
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

/// Runs frames until the background job is over (at most `max_frames`).
fn finish_job(h: &mut Harness<'_, SphereLabApp>, max_frames: usize) {
    for _ in 0..max_frames {
        if h.state().tools().job.is_none() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
        h.run_steps(1);
    }
    panic!("the job did not finish within {max_frames} frames");
}

/// A small sweep runs from its tab; a cell equals a single run at its gains; clicking a cell
/// loads its gains into the live simulation.
#[test]
fn sweep_runs_and_a_cell_loads_its_gains() {
    use sphere_lab::sim::batch::{run_one, set};
    let mut h = linked("preset=fig10-11-smc-corrected");
    h.run_steps(2);
    h.get_by_label("Gain sweep").click();
    h.run_steps(2);
    {
        let s = &mut h.state_mut().tools_mut().sweep;
        (s.x.steps, s.y.steps, s.duration_secs) = (3, 2, 2.0);
        s.metric = sphere_lab::sim::batch::Metric::PeakTorque;
    }
    h.run_steps(1); // lay the changed form out before clicking
    h.get_by_label("Run sweep").click();
    h.run_steps(1);
    finish_job(&mut h, 2000);
    let result = h
        .state()
        .tools()
        .sweep_result
        .clone()
        .expect("a sweep result");
    assert_eq!(result.values.len(), 6);
    // Cell (2, 1) against a run of its own.
    let mut single = h.state().session().draft().clone();
    single.duration_secs = 2.0;
    set(&mut single, &result.spec.x.param, result.x_values[2]).unwrap();
    set(&mut single, &result.spec.y.param, result.y_values[1]).unwrap();
    let alone = run_one(&single).metrics.peak_torque_nm;
    assert_eq!(result.value(2, 1).to_bits(), alone.to_bits());
    // Click the top-right cell.
    h.run_steps(2);
    let rect = marked(&h.ctx, "heatmap");
    let cell = egui::pos2(
        rect.max.x - rect.width() / 6.0,
        rect.min.y + rect.height() / 4.0,
    );
    h.hover_at(cell);
    h.run_steps(1);
    h.drag_at(cell);
    h.run_steps(1);
    h.drop_at(cell);
    h.run_steps(2);
    let gains = h.state().session().simulation().scenario().controller.smc;
    assert_eq!(gains.lambda, [result.x_values[2]; 2]);
    assert_eq!(gains.gamma, [result.y_values[1]; 2]);
}

#[test]
fn bad_sweep_input_is_named_and_nothing_runs() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Gain sweep").click();
    h.run_steps(2);
    type Spoil = fn(&mut sphere_lab::sim::batch::sweep::SweepSpec);
    let cases: [(&str, Spoil); 4] = [
        ("sweep.x.steps", |s| s.x.steps = 0),
        ("sweep.y.steps", |s| s.y.steps = 10_000),
        ("sweep.x.max", |s| (s.x.min, s.x.max) = (50.0, 10.0)),
        ("sweep.duration_secs", |s| s.duration_secs = -1.0),
    ];
    for (field, spoil) in cases {
        let good = h.state().tools().sweep.clone();
        spoil(&mut h.state_mut().tools_mut().sweep);
        h.get_by_label("Run sweep").click();
        h.run_steps(2);
        assert!(
            h.state().tools().job.is_none(),
            "{field}: a bad sweep must not start"
        );
        assert!(
            h.query_by_label_contains(field).is_some(),
            "{field}: the message names the field"
        );
        h.state_mut().tools_mut().sweep = good;
    }
}

/// Cancel stops a long sweep at once and the app keeps drawing.
#[test]
fn a_sweep_is_cancelled_promptly() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Gain sweep").click();
    h.run_steps(2);
    {
        let s = &mut h.state_mut().tools_mut().sweep;
        (s.x.steps, s.y.steps) = (40, 40);
    }
    h.get_by_label("Run sweep").click();
    h.run_steps(3);
    assert!(h.state().tools().job.is_some());
    let started = std::time::Instant::now();
    h.get_by_label("Cancel").click();
    h.run_steps(1);
    assert!(h.state().tools().job.is_none());
    assert!(
        started.elapsed().as_secs_f64() < 1.0,
        "cancel took {:?}",
        started.elapsed()
    );
    assert!(h.state().tools().sweep_result.is_none());
}

/// Auto-tune from the printed gains on the corrected design lowers the cost; "Apply best"
/// puts the best gains into the simulation.
#[test]
fn auto_tune_lowers_the_cost_and_applies_the_best() {
    let mut h = linked("preset=fig10-11-smc-corrected");
    h.run_steps(2);
    h.get_by_label("Auto-tune").click();
    h.run_steps(2);
    {
        let t = &mut h.state_mut().tools_mut().tune;
        t.params.truncate(1);
        t.max_iterations = 4;
        t.duration_secs = 3.0;
    }
    h.run_steps(1); // lay the changed form out before clicking
    h.get_by_label("Run auto-tune").click();
    h.run_steps(1);
    finish_job(&mut h, 4000);
    let result = h
        .state()
        .tools()
        .tune_result
        .clone()
        .expect("a tune result");
    assert!(result.best_cost <= result.start_cost, "{result:?}");
    h.get_by_label("Apply best").click();
    h.run_steps(2);
    assert_eq!(
        h.state()
            .session()
            .simulation()
            .scenario()
            .controller
            .smc
            .lambda,
        [result.best_params[0]; 2]
    );
}

#[test]
fn monte_carlo_runs_from_its_tab() {
    let mut h = linked("preset=fig10-11-smc-corrected");
    h.run_steps(2);
    h.get_by_label("Monte Carlo").click();
    h.run_steps(2);
    {
        let m = &mut h.state_mut().tools_mut().montecarlo;
        (m.runs, m.duration_secs, m.spread_percent) = (6, 2.0, 20.0);
        m.metric = sphere_lab::sim::batch::Metric::PeakTorque;
    }
    h.run_steps(1); // lay the changed form out before clicking
    h.get_by_label("Run Monte Carlo").click();
    h.run_steps(1);
    finish_job(&mut h, 2000);
    let error = format!("{:?}", h.state().tools().error);
    let result = h.state().tools().montecarlo_result.clone().expect(&error);
    assert_eq!(result.runs.len(), 6);
    assert!(h.query_by_label_contains("over the top").is_some());
    // Clicking a bar loads that bin's representative run, plant and all.
    h.run_steps(2);
    let middle = marked(&h.ctx, "histogramBar0").center();
    // The tab's 20 bins: the first holds the smallest value, so it is not empty.
    let run = result.histogram(20)[0].representative_run.unwrap();
    h.hover_at(middle);
    h.run_steps(1);
    h.drag_at(middle);
    h.run_steps(1);
    h.drop_at(middle);
    h.run_steps(2);
    let expected = result.scenario_of_run(run).unwrap();
    assert_eq!(
        h.state().session().simulation().scenario().plant,
        expected.plant
    );
    assert_eq!(h.state().session().simulation().time(), 0.0);
    h.state_mut().tools_mut().montecarlo.runs = 0;
    h.run_steps(1);
    h.get_by_label("Run Monte Carlo").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("montecarlo.runs").is_some());
}

/// Without worker threads (the web build) a job runs in slices of each frame; its result is
/// the threaded one's, and it reports its throughput while simulating.
#[test]
fn sliced_jobs_match_threaded_ones() {
    use sphere_lab::app::platform::{OpenedFile, Platform};
    struct NoThreads;
    impl Platform for NoThreads {
        fn save_file(&self, _: &str, _: &str, _: &[u8]) -> anyhow::Result<Option<String>> {
            anyhow::bail!("not here")
        }
        fn open_file(&self, _: &egui::Context) {}
        fn open_dropped(&self, _: &egui::DroppedFileHandle, _: &egui::Context) {}
        fn take_opened(&self) -> Option<anyhow::Result<OpenedFile>> {
            None
        }
        fn link_base(&self) -> String {
            String::new()
        }
    }
    let run = |platform: Box<dyn Platform>| {
        let options = AppOptions {
            fresh: true,
            link: Some("preset=fig10-11-smc-corrected".into()),
            ..AppOptions::default()
        };
        let mut h = Harness::builder()
            .with_size([1280.0, 800.0])
            .build_eframe(move |cc| SphereLabApp::new(cc, platform, options));
        h.run_steps(2);
        {
            let s = &mut h.state_mut().tools_mut().sweep;
            (s.x.steps, s.y.steps, s.duration_secs) = (2, 2, 2.0);
            s.metric = sphere_lab::sim::batch::Metric::PeakTorque;
        }
        h.state_mut().run_sweep();
        finish_job(&mut h, 5000);
        let report = h.state().tools().last_run.unwrap();
        (h.state().tools().sweep_result.clone().unwrap(), report)
    };
    let (sliced, report) = run(Box::new(NoThreads));
    let (threaded, threaded_report) = run(Box::<Desktop>::default());
    assert_eq!(sliced.values, threaded.values);
    assert!(report.steps_per_busy_sec().is_some_and(|r| r > 0.0));
    assert_eq!(threaded_report.steps_per_busy_sec(), None);
    assert_eq!(report.steps, 4 * 2000);
}

/// A user who picks the figure-eight is told before the run that it asks too much, fixes the
/// speed with one click, and can switch to the tilt cascade, whose gains and tilt limit are
/// edited like any other field.
#[test]
fn feasibility_and_the_tilt_cascade_work_from_the_panel() {
    use sphere_lab::sim::control::ControllerKind;
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Reference").click();
    h.run_steps(2);
    // (The path combo shares its label with the XY plot's legend.)
    h.state_mut()
        .session_mut()
        .try_edit("reference.shape", |d| {
            d.reference.shape = sphere_lab::sim::reference::PathShape::FigureEight;
        });
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("not feasible at this speed")
            .is_some(),
        "said before the run"
    );
    h.get_by_label_contains("use ω = ").click();
    h.run_steps(2);
    let f = *h.state().session().simulation().feasibility();
    assert!(f.feasible(), "{}", f.summary());
    assert!(h.state().session().draft().reference.angular_rate_radps < 1.0);
    h.get_by_label("control law").click();
    h.run_steps(2);
    h.get_by_label("tilt cascade (SMC, tilt-limited)").click();
    h.run_steps(2);
    assert_eq!(
        h.state().session().draft().controller.kind,
        ControllerKind::TiltCascade
    );
    assert!(h.query_by_label_contains("no field").is_none());
    h.get_by_label("λ_δ").scroll_to_me();
    h.run_steps(20);
    type_into(&mut h, "λ_δ", "20");
    assert_eq!(
        h.state().session().draft().controller.cascade.tilt_lambda,
        20.0
    );
    h.get_by_label("tilt limit δ_max").scroll_to_me();
    h.run_steps(20);
    type_into(&mut h, "tilt limit δ_max", "2");
    let (field, _) = h
        .state()
        .session()
        .field_error()
        .cloned()
        .expect("rejected");
    assert_eq!(field, "max_tilt_rad");
}

/// One source for every field: each number and switch the panel shows is named by a path of
/// the core's tables, and every numeric field of the core is reachable from the panel (the
/// union over the configurations that show different fields), with the cascade's gains and
/// the tilt limit among them.
#[test]
fn every_panel_field_is_in_the_cores_table_and_back() {
    use sphere_lab::sim::control::{ControllerKind, Switching, ZetaChoice};
    use sphere_lab::sim::observer::ObserverKind;
    use sphere_lab::sim::reference::PathShape;
    use std::collections::BTreeSet;
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    for section in [
        "Reference",
        "Initial conditions",
        "Robot",
        "Observer",
        "Noise",
        "Export and share",
    ] {
        h.get_by_label(section).scroll_to_me();
        h.run_steps(20);
        h.get_by_label(section).click();
        h.run_steps(2);
    }
    let mut shown = BTreeSet::new();
    let configurations: [fn(&mut sphere_lab::sim::Scenario); 5] = [
        |d| {
            d.controller.kind = ControllerKind::Smc;
            d.controller.smc.zeta.choice = ZetaChoice::Custom;
            d.controller.smc.switching = Switching::Tanh;
            d.observer.kind = ObserverKind::ModelBased;
            d.reference.governor.enabled = true;
            d.reference.soft_start = true;
        },
        |d| {
            d.controller.kind = ControllerKind::TiltCascade;
            d.reference.shape = PathShape::Line;
        },
        |d| d.controller.kind = ControllerKind::FeedbackLinearization,
        |d| d.noise.enabled = true,
        |d| {
            d.input_map = sphere_lab::sim::params::InputMap::Motor;
            d.motor.enabled = true;
            d.max_tilt_rad = 0.8;
        },
    ];
    for configure in configurations {
        h.state_mut()
            .session_mut()
            .try_edit("controller.kind", configure);
        assert!(h.state().session().field_error().is_none());
        h.run_steps(3);
        assert!(h.query_by_label_contains("no field").is_none());
        assert!(h.query_by_label_contains("no switch").is_none());
        shown.extend(h.state().panel_fields().iter().cloned());
    }
    let mut draft = h.state().session().draft().clone();
    let numbers: BTreeSet<String> = draft
        .numeric_fields()
        .into_iter()
        .map(|(f, _)| f.path)
        .collect();
    let switches: BTreeSet<String> = draft
        .switches_mut()
        .into_iter()
        .map(|(p, _, _)| p.to_string())
        .collect();
    for path in &shown {
        assert!(
            numbers.contains(path) || switches.contains(path),
            "the panel shows {path}, which the core does not know"
        );
    }
    let unreachable: Vec<_> = numbers
        .union(&switches)
        .filter(|p| !shown.contains(*p))
        .collect();
    assert!(unreachable.is_empty(), "not in the panel: {unreachable:?}");
}

/// A platform whose open dialog always answers with `answer`.
struct Picks {
    answer: Result<sphere_lab::app::platform::OpenedFile, String>,
    opened: std::cell::RefCell<Option<Result<sphere_lab::app::platform::OpenedFile, String>>>,
}

impl sphere_lab::app::platform::Platform for Picks {
    fn save_file(&self, _: &str, _: &str, _: &[u8]) -> anyhow::Result<Option<String>> {
        Ok(None)
    }
    fn open_file(&self, _: &egui::Context) {
        *self.opened.borrow_mut() = Some(self.answer.clone());
    }
    fn open_dropped(&self, _: &egui::DroppedFileHandle, _: &egui::Context) {}
    fn take_opened(&self) -> Option<anyhow::Result<sphere_lab::app::platform::OpenedFile>> {
        self.opened
            .borrow_mut()
            .take()
            .map(|r| r.map_err(anyhow::Error::msg))
    }
    fn link_base(&self) -> String {
        String::new()
    }
}

fn notice_texts(h: &Harness<'_, SphereLabApp>) -> Vec<String> {
    h.state().notices().iter().map(|n| n.text.clone()).collect()
}

/// "Open…" and the O key load the file the dialog answers with; a bad file is named in the
/// notice and changes nothing.
#[test]
fn a_scenario_file_opens_from_the_dialog() {
    use sphere_lab::app::platform::OpenedFile;
    use sphere_lab::sim::presets::preset;
    let mut wanted = preset("fig10-11-smc-corrected").unwrap();
    wanted.name = "from a file".into();
    let file = OpenedFile {
        name: "mine.json".into(),
        text: wanted.to_json(),
    };
    let options = || AppOptions {
        fresh: true,
        ..AppOptions::default()
    };
    let mut h = Harness::builder()
        .with_size([1280.0, 800.0])
        .build_eframe(move |cc| {
            let platform = Picks {
                answer: Ok(file),
                opened: Default::default(),
            };
            SphereLabApp::new(cc, Box::new(platform), options())
        });
    h.run_steps(2);
    h.get_by_label("Export and share").scroll_to_me();
    h.run_steps(20);
    h.get_by_label("Export and share").click();
    h.run_steps(2);
    h.get_by_label("Open…").scroll_to_me();
    h.run_steps(20);
    h.get_by_label("Open…").click();
    h.run_steps(2);
    assert_eq!(h.state().session().draft(), &wanted);
    assert_eq!(h.state().session().preset_name(), None);
    assert!(notice_texts(&h).iter().any(|t| t == "Loaded mine.json."));

    let mut h = Harness::builder()
        .with_size([1280.0, 800.0])
        .build_eframe(move |cc| {
            let platform = Picks {
                answer: Ok(OpenedFile {
                    name: "broken.json".into(),
                    text: "{\"version\": 1, \"dt_secs\": -1}".into(),
                }),
                opened: Default::default(),
            };
            SphereLabApp::new(cc, Box::new(platform), options())
        });
    h.run_steps(2);
    let before = h.state().session().draft().clone();
    h.key_press(egui::Key::O);
    h.run_steps(2);
    assert_eq!(h.state().session().draft(), &before);
    let texts = notice_texts(&h);
    assert!(
        texts
            .iter()
            .any(|t| t.starts_with("broken.json not loaded:") && t.contains("dt_secs")),
        "{texts:?}"
    );
}

/// A file dropped on the window, as the desktop integration hands it over.
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

/// A scenario JSON dropped on the window loads; one too large, not UTF-8, not a scenario or
/// not a plain file is refused with a message naming it.
#[test]
fn a_dropped_scenario_file_loads() {
    use sphere_lab::sim::presets::preset;
    let dir = tempfile::tempdir().unwrap();
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    let mut drop = |name: &str, bytes: Option<Vec<u8>>| {
        let path = dir.path().join(name);
        match bytes {
            Some(bytes) => std::fs::write(&path, bytes).unwrap(),
            None => std::fs::create_dir(&path).unwrap(),
        }
        h.input_mut()
            .dropped_files
            .push(std::sync::Arc::new(Dropped(path)));
        h.run_steps(2);
        (h.state().session().draft().clone(), notice_texts(&h))
    };
    let mut wanted = preset("robust-circle").unwrap();
    wanted.name = "dropped".into();
    let (loaded, _) = drop("drop.json", Some(wanted.to_json().into_bytes()));
    assert_eq!(loaded, wanted);
    for (name, bytes, says) in [
        (
            "huge.json",
            Some(vec![b' '; 300 * 1024]),
            "is more than the 262144 bytes",
        ),
        (
            "latin1.json",
            Some(vec![b'{', 0xe9, b'}']),
            "is not UTF-8 text",
        ),
        ("list.json", Some(b"[]".to_vec()), "expected a JSON object"),
        ("folder.json", None, "it is a directory"),
    ] {
        let (draft, texts) = drop(name, bytes);
        assert_eq!(draft, wanted, "{name} changed the scenario");
        assert!(
            texts.iter().any(|t| t.contains(name) && t.contains(says)),
            "{name}: {texts:?}"
        );
    }
}

/// The timeline's track, and the x of time `t_secs` on it.
fn track(h: &Harness<'_, SphereLabApp>) -> egui::Rect {
    h.get_by_label("timeline").rect()
}

fn x_of(h: &Harness<'_, SphereLabApp>, t_secs: f64) -> f32 {
    let rect = track(h);
    let latest = h.state().session().latest_time();
    rect.left() + (t_secs / latest) as f32 * rect.width()
}

/// The record the edited run shows now.
fn shown(h: &Harness<'_, SphereLabApp>) -> sphere_lab::sim::record::StepRecord {
    let session = h.state().session();
    session.simulation().records()[session.shown_index(session.active())]
}

/// Dragging the timeline shows that instant everywhere from the history: the 3D pose, the
/// robot marker and the readout are the record's at that time; Home and End go to the ends;
/// nothing is simulated meanwhile.
#[test]
fn the_timeline_shows_the_recorded_past() {
    let mut h = harness(AppOptions {
        link: Some("preset=fig4-7-corrected".into()),
        warm_start_secs: 4.0,
        ..AppOptions::default()
    });
    h.run_steps(3);
    let latest = h.state().session().latest_time();
    let records = h.state().session().simulation().records().len();
    let y = track(&h).center().y;
    h.drag_at(egui::pos2(x_of(&h, 3.0), y));
    h.run_steps(1);
    for t in [2.5, 2.0, 1.5] {
        h.hover_at(egui::pos2(x_of(&h, t), y));
        h.run_steps(1);
    }
    h.drop_at(egui::pos2(x_of(&h, 1.5), y));
    h.run_steps(2);
    let session = h.state().session();
    let t = session.view_time();
    assert!((t - 1.5).abs() < 0.05, "dragged to {t}");
    assert!(!session.is_live() && !session.is_playing());
    assert_eq!(
        session.latest_time(),
        latest,
        "viewing the past never simulates"
    );
    assert_eq!(session.simulation().records().len(), records);
    let r = shown(&h);
    assert!((r.t_secs - t).abs() <= 1e-3 + 1e-9);
    let (drawn_t, drawn_xy) = h.state().view3d().shown.unwrap();
    assert_eq!(drawn_t, r.t_secs, "the 3D view draws the instant");
    assert_eq!(drawn_xy, [r.position.x, r.position.y]);
    let readout = format!(
        "at {:.3} s: e = ({:+.2e}",
        r.t_secs,
        r.position.x - r.path_pos.x
    );
    assert!(h.query_by_label_contains(&readout).is_some(), "{readout}");

    h.key_press(egui::Key::Home);
    h.run_steps(1);
    assert_eq!(h.state().session().view_time(), 0.0);
    assert_eq!(shown(&h).t_secs, 0.0);
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(1);
    assert!((h.state().session().view_time() - 0.01).abs() < 1e-12);
    h.key_press(egui::Key::End);
    h.run_steps(1);
    assert!(h.state().session().is_live());
    assert_eq!(shown(&h).t_secs, latest);
}

/// Play from the past replays the recorded history untouched, then simulates on.
#[test]
fn play_from_the_past_replays_then_goes_on() {
    let mut h = harness(AppOptions {
        link: Some("preset=fig4-7-corrected".into()),
        warm_start_secs: 1.0,
        ..AppOptions::default()
    });
    h.run_steps(2);
    let history: Vec<_> = h.state().session().simulation().records().to_vec();
    h.state_mut().session_mut().seek(0.9);
    h.state_mut().session_mut().set_speed(0.2);
    h.state_mut().session_mut().set_playing(true);
    let mut seen = Vec::new();
    for _ in 0..200 {
        h.run_steps(1);
        let session = h.state().session();
        if session.is_live() {
            break;
        }
        assert_eq!(session.latest_time(), 1.0, "replaying does not simulate");
        seen.push(shown(&h));
    }
    assert!(seen.len() > 2, "the replay took frames");
    for r in &seen {
        let k = (r.t_secs / 1e-3).round() as usize;
        assert_eq!(r, &history[k], "replayed values are the recorded ones");
    }
    for _ in 0..10 {
        h.run_steps(1);
    }
    let session = h.state().session();
    assert!(session.latest_time() > 1.0, "then it simulates on");
    assert_eq!(session.simulation().records()[..history.len()], history[..]);
}

/// "Continue from here" replays the run exactly up to the instant shown, drops the rest
/// (and says so), and goes on with the gains edited meanwhile.
#[test]
fn continuing_from_the_past_branches_the_run() {
    let mut h = harness(AppOptions {
        link: Some("preset=fig4-7-corrected".into()),
        warm_start_secs: 2.0,
        ..AppOptions::default()
    });
    h.run_steps(2);
    // A live edit during the run, then more run: the replay must apply it at its step.
    h.state_mut()
        .session_mut()
        .try_edit("controller.smc.lambda[0]", |d| {
            d.controller.smc.lambda[0] = 30.0
        });
    h.state_mut().session_mut().advance(500);
    let history: Vec<_> = h.state().session().simulation().records().to_vec();
    h.state_mut().session_mut().seek(2.3);
    h.run_steps(1);
    h.state_mut()
        .session_mut()
        .try_edit("controller.smc.lambda[0]", |d| {
            d.controller.smc.lambda[0] = 20.0
        });
    h.run_steps(1);
    h.get_by_label("Continue from here with the current gains")
        .click();
    h.run_steps(2);
    let session = h.state().session();
    assert!(session.is_live() && !session.is_playing());
    let records = session.simulation().records();
    assert_eq!(records.len(), 2301);
    assert_eq!(
        records[..],
        history[..2301],
        "the history up to the instant, exactly"
    );
    assert_eq!(
        session.simulation().scenario().controller.smc.lambda[0],
        20.0
    );
    let texts = notice_texts(&h);
    assert!(
        texts
            .iter()
            .any(|t| t.contains("Continued from t = 2.300 s")
                && t.contains("0.200 s recorded after it were dropped")),
        "{texts:?}"
    );
    h.state_mut().session_mut().advance(10);
    assert_ne!(
        h.state().session().simulation().records()[2305].torque,
        history[2305].torque,
        "it goes on with the new gain"
    );
}

/// An event's marker on the timeline (and the event in the status bar) jumps to that
/// event's step, paused; a link can carry the instant.
#[test]
fn events_on_the_timeline_jump_to_their_step() {
    let mut h = harness(AppOptions {
        link: Some("preset=fig4-7-printed".into()),
        warm_start_secs: 0.5,
        ..AppOptions::default()
    });
    h.run_steps(2);
    let over_top = h
        .state()
        .session()
        .events()
        .iter()
        .find(|e| matches!(e.kind, sphere_lab::sim::record::EventKind::OverTop { .. }))
        .cloned()
        .expect("the printed design throws the pendulum over the top");
    let y = track(&h).center().y;
    let near = egui::pos2(x_of(&h, over_top.t_secs) + 2.0, y);
    h.drag_at(near);
    h.run_steps(1);
    h.drop_at(near);
    h.run_steps(2);
    let session = h.state().session();
    assert!(!session.is_playing());
    assert_eq!(session.view_time(), over_top.t_secs);
    assert_eq!(shown(&h).t_secs, over_top.t_secs);
    // The status bar's latest event, clicked, shows its instant too.
    h.key_press(egui::Key::End);
    h.run_steps(1);
    let latest = h
        .state()
        .session()
        .events()
        .iter()
        .rev()
        .find(|e| {
            use sphere_lab::sim::record::EventKind::*;
            matches!(
                e.kind,
                OverTop { .. } | PastHorizontal { .. } | JNearZero { .. }
            )
        })
        .cloned()
        .unwrap();
    h.get_by_label(&latest.message()).click();
    h.run_steps(2);
    assert_eq!(h.state().session().view_time(), latest.t_secs);

    let h = linked(&format!("preset=fig4-7-printed&t={}", over_top.t_secs));
    let session = h.state().session();
    assert!((session.view_time() - over_top.t_secs).abs() < 1e-9);
    assert!(!session.is_playing());
}

/// Files saved: name and bytes.
type SavedFiles = std::sync::Arc<std::sync::Mutex<Vec<(String, Vec<u8>)>>>;

/// A platform that keeps what the app saves.
#[derive(Default)]
struct Saves(SavedFiles);

impl sphere_lab::app::platform::Platform for Saves {
    fn save_file(&self, name: &str, _: &str, bytes: &[u8]) -> anyhow::Result<Option<String>> {
        self.0.lock().unwrap().push((name.into(), bytes.to_vec()));
        Ok(Some(format!("saved {name}")))
    }
    fn open_file(&self, _: &egui::Context) {}
    fn open_dropped(&self, _: &egui::DroppedFileHandle, _: &egui::Context) {}
    fn take_opened(&self) -> Option<anyhow::Result<sphere_lab::app::platform::OpenedFile>> {
        None
    }
    fn link_base(&self) -> String {
        String::new()
    }
}

/// Records a 2 s clip of the 3D view at 30 frames/s from the history; returns the file.
fn record_clip() -> Vec<u8> {
    use sphere_lab::app::share::clips::{ClipSpec, Framing};
    let saves = Saves::default();
    let files = std::sync::Arc::clone(&saves.0);
    let options = AppOptions {
        fresh: true,
        link: Some("preset=fig4-7-corrected".into()),
        warm_start_secs: 3.0,
        ..AppOptions::default()
    };
    let mut h = Harness::builder()
        .with_size([1280.0, 800.0])
        .wgpu()
        .build_eframe(move |cc| SphereLabApp::new(cc, Box::new(saves), options));
    h.run_steps(2);
    let spec = ClipSpec {
        from_secs: 0.5,
        to_secs: 2.5,
        fps: 30,
        framing: Framing::View3d,
    };
    h.state_mut().start_recording(spec).unwrap();
    let mut times = Vec::new();
    for _ in 0..400 {
        h.run_steps(1);
        if h.state().recording().is_none() {
            break;
        }
        times.push(h.state().session().view_time());
    }
    assert!(h.state().recording().is_none(), "the clip finished");
    assert_eq!(
        h.state().session().latest_time(),
        3.0,
        "recording never simulates"
    );
    let files = files.lock().unwrap();
    let notices = notice_texts(&h);
    let (name, bytes) = files
        .last()
        .unwrap_or_else(|| panic!("not saved: {notices:?}"));
    assert_eq!(name, "sphere-lab-fig4-7-corrected-clip.png");
    bytes.clone()
}

/// A clip is rendered frame by frame from the history: 60 frames of the 3D view's size that a
/// standard decoder reads, showing motion, the same file every time.
#[test]
fn a_clip_of_the_history_is_frame_accurate() {
    use image::AnimationDecoder;
    let file = record_clip();
    let decoder = image::codecs::png::PngDecoder::new(std::io::Cursor::new(&file)).unwrap();
    let frames: Vec<_> = decoder
        .apng()
        .unwrap()
        .into_frames()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(frames.len(), 60);
    let (w, h) = frames[0].buffer().dimensions();
    assert!(w > 300 && h > 200, "{w}×{h}: the 3D view");
    assert!(frames.iter().all(|f| f.buffer().dimensions() == (w, h)));
    assert_ne!(frames[0].buffer(), frames[59].buffer(), "the robot moves");
    assert_eq!(
        record_clip(),
        file,
        "frame-accurate: the same clip every time"
    );
}

/// Embed mode is chromeless (no panel, no tabs) with the views asked for, a link to the full
/// app, and play/pause; it works down to 320 × 240; the host's commands are obeyed.
#[test]
fn embed_mode_shows_the_chosen_views_at_any_size() {
    for size in [[320.0, 240.0], [800.0, 450.0]] {
        let mut h = app(
            AppOptions {
                link: Some(
                    "embed=1&preset=fig4-7-printed&show=3d,xy,error,torque,tilt,surface".into(),
                ),
                ..AppOptions::default()
            },
            size,
            true,
        );
        h.run_steps(3);
        h.render().unwrap();
        assert!(h.query_by_label("preset").is_none(), "no panel");
        assert!(h.query_by_label("Gain sweep").is_none(), "no tabs");
        assert!(h.query_by_label_contains("open in Sphere Lab").is_some());
        h.get_by_label("Play").click();
        h.run_steps(5);
        assert!(h.state().session().latest_time() > 0.0);
        assert!(
            h.state().view3d().rect.width() > 20.0,
            "the 3D view is laid out"
        );
    }
}

/// What a lesson number should be in the run shown, read from the run itself (its events,
/// records, metrics and scenario) rather than through the lesson.
fn expected_number(q: Quantity, sim: &Simulation) -> Option<f64> {
    let m = sim.metrics();
    let s = sim.scenario();
    let first = |class: Class| {
        sim.monitor().events.iter().find(|e| match class {
            Class::OverTop => matches!(e.kind, EventKind::OverTop { .. }),
            Class::PastHorizontal => matches!(e.kind, EventKind::PastHorizontal { .. }),
        })
    };
    let tilt_error = |r: &StepRecord| {
        let e = r.tilt_hat() - r.tilt();
        e.x.abs().max(e.y.abs())
    };
    let v = match q {
        Quantity::FirstEventSecs(class) => first(class)?.t_secs,
        Quantity::JAtFirstEvent(class) => {
            // J11 = 20(1 + cos δx)/(3cos²δx − 14) with the paper's map and robot, and J22 the
            // same in δy with the opposite sign (NOTES §2; J = diag(−3.636, 3.636) at rest).
            assert_eq!(s.input_map, InputMap::Paper);
            let e = first(class)?;
            let r = sim.records().iter().find(|r| r.t_secs >= e.t_secs - 1e-9)?;
            let (delta, sign) = match e.kind {
                EventKind::OverTop { axis } | EventKind::PastHorizontal { axis } if axis == "x" => {
                    (r.tilt().x, 1.0)
                }
                _ => (r.tilt().y, -1.0),
            };
            let c = delta.cos();
            sign * 20.0 * (1.0 + c) / (3.0 * c * c - 14.0)
        }
        // Every lesson run starts at rest with the estimate right: J(x̂(0)) is J at rest.
        Quantity::JAtRest => sim.records()[0].j.x,
        Quantity::TorqueLimit => s.controller.torque_limit_nm,
        Quantity::StopSecs => sim.records().last()?.t_secs,
        Quantity::RmsError => m.rms_error_m,
        Quantity::MaxError => m.max_error_m,
        Quantity::PathRmsError => m.path_rms_error_m,
        Quantity::ProgressLag => m.progress_lag_secs,
        Quantity::PeakTorque => m.peak_torque_nm,
        Quantity::MaxTilt => m.max_tilt_rad,
        Quantity::OverTopCount => f64::from(m.over_top_count),
        Quantity::TiltEstimateErrorAtStart => tilt_error(sim.records().first()?),
        Quantity::TiltEstimateErrorAtStop => tilt_error(sim.records().last()?),
        Quantity::PrintedLyapunovMin | Quantity::PrintedLyapunovMax => {
            // sym(ζ)γζ⁻¹ for ζ = [[1, ½], [−1, ½]] (ζ⁻¹ = [[½, −½], [1, 1]]) by hand, then
            // the eigenvalues of its symmetric part [[p, q], [q, r]].
            let [g1, g2] = s.controller.smc.gamma;
            let (p, r) = (0.5 * g1 - 0.25 * g2, 0.125 * g1 + 0.5 * g2);
            let q_ = 0.5 * ((-0.5 * g1 - 0.25 * g2) + (-0.125 * g1 + 0.5 * g2));
            let (mean, half) = (0.5 * (p + r), (0.25 * (p - r).powi(2) + q_ * q_).sqrt());
            if q == Quantity::PrintedLyapunovMin {
                mean - half
            } else {
                mean + half
            }
        }
        Quantity::ObserverRank => match s.observer.kind {
            ObserverKind::PaperLiteral => {
                8.0 - paper_error_eigenvalues()
                    .iter()
                    .filter(|e| e.norm() < 1e-6)
                    .count() as f64
            }
            _ => 8.0,
        },
        Quantity::InitialDistance => {
            let r = &sim.records()[0];
            (r.position - r.reference_pos).norm()
        }
        Quantity::SoftStartSecs => s.reference.soft_start_secs,
        Quantity::NoisePower => s.noise.power,
        Quantity::ThetaPole => s.observer.poles[0].theta,
        Quantity::TiltLimit => s.max_tilt_rad,
        Quantity::PeakDemand => Feasibility::of(s).peak_accel_mps2,
        Quantity::Capacity => Feasibility::of(s).capacity_mps2,
    };
    v.is_finite().then_some(v)
}

/// The lesson walks its steps with Next and Back (buttons and keys): each step loads its own
/// scenario and text, plays to its stop and pauses there, and every number in its paragraph
/// is the run's own figure, formatted as shown.
#[test]
fn lesson_steps_quote_the_numbers_of_their_runs() {
    for lesson in lesson::LESSONS {
        lesson_quotes_its_runs(lesson);
    }
}

fn lesson_quotes_its_runs(lesson: &lesson::Lesson) {
    let mut h = linked(&format!("lesson={}&step=1", lesson.id));
    h.run_steps(2);
    let mut seen = Vec::new();
    for (i, step) in lesson.steps.iter().enumerate() {
        let app = h.state();
        let guide = app.guide().expect("the lesson is open");
        assert_eq!(guide.step, i);
        let sim = app.session().simulation();
        assert_eq!(sim.scenario(), &step.scenario().unwrap(), "step {}", i + 1);
        let text = guide.paragraph.clone();
        assert!(h.query_by_label(&text).is_some(), "the paragraph is shown");
        assert!(!text.contains('{'), "every placeholder filled: {text}");
        for number in step.numbers {
            let q = number.quantity;
            let value = expected_number(q, sim)
                .unwrap_or_else(|| panic!("step {}: {q:?} has a value in the run", i + 1));
            let shown = format!("{:.*}", number.decimals, value * number.scale);
            assert!(
                text.contains(&shown),
                "step {}: {q:?} = {shown} in {text}",
                i + 1
            );
        }
        seen.push((sim.scenario().name.clone(), text));
        if i + 1 < lesson.steps.len() {
            if i % 2 == 0 {
                h.get_by_label("Next ▶").click();
            } else {
                h.key_press(egui::Key::N);
            }
            h.run_steps(2);
        }
    }
    // Each step says something of its own.
    for (i, a) in seen.iter().enumerate() {
        assert!(
            seen[i + 1..].iter().all(|b| b.1 != a.1),
            "step {} repeats",
            i + 1
        );
    }
    h.get_by_label("◀ Back").click();
    h.run_steps(2);
    assert_eq!(h.state().guide().unwrap().step, lesson.steps.len() - 2);
    h.key_press(egui::Key::B);
    h.run_steps(2);
    let app = h.state();
    assert_eq!(app.guide().unwrap().step, lesson.steps.len() - 3);
    assert_eq!(
        app.guide().unwrap().paragraph,
        seen[lesson.steps.len() - 3].1
    );
    assert_eq!(
        app.session().simulation().scenario().name,
        seen[lesson.steps.len() - 3].0
    );
}

/// A step plays its run from the start and pauses at its stop: the first over-top event of
/// the printed design, slowed down.
#[test]
fn a_lesson_step_plays_to_its_event_and_pauses() {
    let mut h = linked("lesson=why-printed-fails&step=1");
    h.run_steps(2);
    let stop = {
        let session = h.state().session();
        assert!(
            session.is_playing() && !session.is_live(),
            "replaying from the start"
        );
        let over = session
            .events()
            .iter()
            .find(|e| matches!(e.kind, EventKind::OverTop { .. }));
        let over = over.expect("the printed design goes over the top").t_secs;
        assert!(
            (session.latest_time() - over).abs() < 1e-9,
            "simulated to the event"
        );
        over
    };
    // 0.1× real time: about 60 frames of 1/60 s to the event.
    for _ in 0..400 {
        h.run_steps(1);
        if !h.state().session().is_playing() {
            break;
        }
    }
    let session = h.state().session();
    assert!(!session.is_playing(), "paused at the stop");
    assert!(session.is_live());
    assert!((session.view_time() - stop).abs() < 1e-9);
    // A restart makes a new run: the card says its numbers are the step's, not this run's.
    h.get_by_label("Reset").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("no longer this step's").is_some());
    h.get_by_label("Replay").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("no longer this step's").is_none());
    h.get_by_label("End lesson").click();
    h.run_steps(2);
    assert!(h.state().guide().is_none());
    assert!(
        h.query_by_label("▶ Lesson").is_some(),
        "the lesson can be opened again"
    );
}

#[test]
fn lesson_links_name_what_is_wrong() {
    for (fragment, says) in [
        (
            "lesson=nope",
            "lesson = `nope` is not a lesson: one of why-printed-fails",
        ),
        ("lesson=why-printed-fails&step=11", "a step from 1 to 10"),
        (
            "lesson=why-printed-fails&step=x",
            "step = `x` is not allowed",
        ),
        ("step=2", "only applies to a lesson"),
        (
            "lesson=why-printed-fails&preset=fig4-7-printed",
            "loads its own scenarios",
        ),
    ] {
        let h = linked(fragment);
        let notices: Vec<_> = h.state().notices().iter().map(|n| n.text.clone()).collect();
        assert!(
            notices.iter().any(|n| n.contains(says)),
            "{fragment}: {notices:?}"
        );
        assert!(h.state().guide().is_none());
    }
}

/// A lesson in an embed: the card above the step's views, down to 320 × 240, with Next.
#[test]
fn a_lesson_works_in_embed_mode() {
    let mut h = app(
        AppOptions {
            link: Some("embed=1&lesson=why-printed-fails&step=3".into()),
            ..AppOptions::default()
        },
        [320.0, 240.0],
        false,
    );
    h.run_steps(3);
    assert_eq!(h.state().guide().unwrap().step, 2);
    assert!(h.query_by_label("preset").is_none(), "no panel");
    assert!(
        h.query_by_label("End lesson").is_none(),
        "an embed stays in the lesson"
    );
    h.get_by_label("Next ▶").click();
    h.run_steps(2);
    let app = h.state();
    assert_eq!(app.guide().unwrap().step, 3);
    assert_eq!(
        app.session().simulation().scenario().observer.kind,
        ObserverKind::PaperLiteral,
        "step 4 runs the eq. 25 observer"
    );
}

/// Drawn lean (for a software renderer, which compiles a pipeline at its first draw), the
/// 3D view draws its first scene before the first frame is laid out: that frame's paint
/// makes no pipeline and no second target. Drawn full, the paint makes them.
#[test]
fn the_lean_view_draws_its_first_scene_ahead() {
    use std::sync::atomic::Ordering;
    for (rendering, ahead) in [(Rendering::Lean, true), (Rendering::Full, false)] {
        let mut h = app(
            AppOptions {
                rendering,
                ..AppOptions::default()
            },
            [1280.0, 800.0],
            true,
        );
        let stats = |h: &Harness<'_, SphereLabApp>| {
            let s = h.state().view3d().render_stats().unwrap();
            let made = |n: &std::sync::atomic::AtomicU32| n.load(Ordering::Relaxed);
            (made(&s.mesh_pipelines_made), made(&s.targets_made))
        };
        h.run_steps(1);
        let (before_paint, _) = stats(&h);
        h.render().unwrap();
        let (after_paint, targets) = stats(&h);
        assert!(
            after_paint >= 2,
            "{rendering:?}: the scene has opaque and translucent meshes"
        );
        assert_eq!(
            before_paint == after_paint,
            ahead,
            "{rendering:?}: {before_paint} → {after_paint}"
        );
        assert_eq!(targets, 1, "{rendering:?}");
    }
}

/// On lavapipe, a software renderer, `auto` draws lean: the panels and plot areas are left
/// to the clear colour (the panel colour), the 3D view is not multisampled; the snapshot
/// shows that look. Without a render state `auto` draws full.
#[test]
fn a_software_renderer_gets_the_lean_look() {
    let on = |wgpu: bool| {
        let options = AppOptions {
            fresh: true,
            warm_start_secs: 6.0,
            ..AppOptions::default()
        };
        assert_eq!(options.rendering, Rendering::Auto);
        let builder = Harness::builder()
            .with_size([1280.0, 800.0])
            .with_step_dt(0.1);
        let builder = if wgpu { builder.wgpu() } else { builder };
        builder.build_eframe(move |cc| SphereLabApp::new(cc, Box::new(Desktop::default()), options))
    };
    let mut h = on(true);
    h.run_steps(4);
    assert!(h.state().is_lean(), "lavapipe is a software renderer");
    h.snapshot("default_layout_lean");
    let mut plain = on(false);
    plain.run_steps(2);
    assert!(!plain.state().is_lean());
}

/// At 1× the shown time keeps real time (frames of 0.1 s here); when one frame may not take
/// the steps the speed asks for (10× at dt = 10 µs needs 100 000 steps per frame, the cap is
/// 10 000), the panel says how fast it really plays.
#[test]
fn the_panel_says_when_the_simulation_cannot_keep_up() {
    let mut h = linked("preset=fig4-7-corrected&play=1");
    h.run_steps(15);
    let pace = h
        .state()
        .session()
        .pace()
        .expect("a second and more played");
    assert!((pace - 1.0).abs() < 0.01, "{pace}");
    assert!(h.query_by_label_contains("instead of").is_none());
    let session = h.state_mut().session_mut();
    session.try_edit("dt_secs", |s| {
        s.dt_secs = 1e-5;
        s.duration_secs = 5.0;
    });
    assert_eq!(session.field_error(), None);
    session.set_speed(10.0);
    session.set_playing(true);
    h.run_steps(15);
    let pace = h.state().session().pace().unwrap();
    assert!(
        (pace - 1.0).abs() < 0.01,
        "10 000 steps of 10 µs per 0.1 s frame: {pace}"
    );
    assert!(
        h.query_by_label_contains("Playing at 1.00× instead of 10×")
            .is_some()
    );
}

/// On a phone (390 × 844 points) the panel is a drawer: the views take the width (3D view
/// above the tracking error), "Panel ▶" opens the panel over them, a gain typed there is
/// used, "◀ Views" closes it; buttons are finger-sized. A tablet (768 × 1024) keeps the side
/// panel.
#[test]
fn a_phone_gets_the_panel_as_a_drawer() {
    let mut h = app(
        AppOptions {
            link: Some("preset=fig4-7-corrected".into()),
            ..AppOptions::default()
        },
        [390.0, 844.0],
        true,
    );
    h.run_steps(3);
    assert_eq!(h.state().narrow_layout(), (true, false));
    assert!(h.query_by_label("preset").is_none(), "the panel is closed");
    let view = h.state().view3d().rect;
    assert!(view.width() > 300.0 && view.height() > 200.0, "{view:?}");
    // The small plot's legend is above it, not over its data.
    let legend = h.get_by_label("— e_x = X − X_d").rect();
    assert!(
        legend.bottom() < view.bottom() + 40.0 && legend.top() > view.bottom(),
        "{legend:?}"
    );
    h.snapshot("phone_views");
    let open = h.get_by_label("Panel ▶");
    assert!(open.rect().height() >= 32.0, "{:?}", open.rect());
    open.click();
    h.run_steps(2);
    assert_eq!(h.state().narrow_layout(), (true, true));
    h.get_by_label("λ x").scroll_to_me();
    h.run_steps(10);
    type_into(&mut h, "λ x", "12");
    assert_eq!(h.state().session().draft().controller.smc.lambda[0], 12.0);
    h.snapshot("phone_drawer");
    h.get_by_label("◀ Views").click();
    h.run_steps(2);
    assert_eq!(h.state().narrow_layout(), (true, false));

    let mut tablet = app(AppOptions::default(), [768.0, 1024.0], false);
    tablet.run_steps(3);
    assert!(!tablet.state().narrow_layout().0);
    assert!(tablet.query_by_label("preset").is_some(), "the side panel");
}
