//! The window as a whole: the default and lesson layouts (snapshots), small windows, embeds, the lean look and the phone layout.

use super::*;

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

/// On a phone a challenge link opens with its task, goal and *Check* in view (the drawer
/// open, not a robot without a task), and the status bar above keeps to a few lines, with
/// the printed design's events too.
#[test]
fn a_phone_opens_a_challenge_with_its_task_in_view() {
    let mut h = app(
        AppOptions {
            link: Some("challenge=fix-zeta".into()),
            ..AppOptions::default()
        },
        [390.0, 844.0],
        false,
    );
    h.run_steps(3);
    assert_eq!(h.state().narrow_layout(), (true, true));
    let check = h.get_by_label("Check").rect();
    assert!(check.top() > 0.0 && check.bottom() < 844.0, "{check:?}");
    let task = h.get_by_label_contains("Challenge: ").rect();
    assert!(task.bottom() < check.top(), "{task:?} {check:?}");
    h.get_by_label("◀ Views").click();
    h.run_steps(2);
    assert_eq!(h.state().narrow_layout(), (true, false), "and it closes");

    for link in [
        "preset=fig4-7-corrected&play=1",
        "preset=fig4-7-printed&play=1",
    ] {
        let mut h = app(
            AppOptions {
                link: Some(link.into()),
                warm_start_secs: 5.0,
                ..AppOptions::default()
            },
            [390.0, 844.0],
            false,
        );
        h.run_steps(4);
        let bar = h.get_by_label("Panel ▶").rect();
        // Three rows at most: the latest event, why the printed design fails, the metrics.
        assert!(
            bar.top() < 120.0,
            "{link}: the status bar ends at {:.0}",
            bar.top()
        );
    }
}
