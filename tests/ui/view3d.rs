//! The 3D view: its image, orbiting, pushes by drag and by button, and rendering at any size.

use super::*;
use sphere_lab::sim::reference::{PathShape, drawn};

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

/// With "Draw a path" on, a drag draws on the floor instead of orbiting: a loop dragged
/// round the view's middle becomes the drawn path.
#[test]
fn a_loop_drawn_on_the_floor_becomes_the_path() {
    let mut h = wgpu_harness(AppOptions::default());
    h.run_steps(2);
    h.get_by_label("Draw a path").click();
    h.run_steps(2);
    let before = *h.state().view3d().camera();
    let rect = h.state().view3d().rect;
    let centre = rect.center() + egui::vec2(0.0, rect.height() * 0.15);
    let at = |i: usize| {
        let a = std::f32::consts::TAU * i as f32 / 24.0;
        centre + 0.25 * rect.height() * egui::vec2(a.sin(), -a.cos())
    };
    h.drag_at(at(0));
    h.run_steps(1);
    for i in 1..=24 {
        h.hover_at(at(i));
        h.run_steps(1);
    }
    h.drop_at(at(24));
    h.run_steps(2);
    assert_eq!(
        *h.state().view3d().camera(),
        before,
        "the drag drew, it did not orbit"
    );
    let reference = &h.state().session().draft().reference;
    assert_eq!(reference.shape, PathShape::Drawn, "{:?}", notice_texts(&h));
    assert_eq!(reference.drawn.len(), 64);
    assert!(drawn::is_closed(&reference.drawn));
    assert!(!h.state().view3d().draw, "drawing ends with the stroke");
}
