//! What a screen reader finds through egui's AccessKit tree (the desktop's, and the one the
//! page mirrors), and where Tab takes a keyboard user.

use super::*;
use egui::accesskit::Role;
use egui_kittest::kittest::NodeT;

/// The label of the focused node, and its bounds' top left corner.
fn focused(h: &Harness<'_, SphereLabApp>) -> Option<(String, [f64; 2])> {
    let node = h.query_by(|n| n.is_focused())?.accesskit_node();
    let b = node.bounding_box()?;
    Some((node.label().unwrap_or_default(), [b.x0, b.y0]))
}

#[test]
fn controls_views_and_plots_have_names_roles_and_values() {
    let mut h = harness(AppOptions::default());
    h.run_steps(3);
    h.get_by_role_and_label(Role::Button, "Play");
    h.get_by_role_and_label(Role::Button, "Reset");
    let preset = h.get_by_role_and_label(Role::ComboBox, "preset");
    let shown = preset.accesskit_node().value().unwrap_or_default();
    assert!(
        shown.contains("corrected"),
        "the preset chooser shows {shown:?}"
    );
    // Every panel field: a spin button named by its label, its value with the unit.
    let spins = h.query_all_by_role(Role::SpinButton).collect::<Vec<_>>();
    assert!(spins.len() > 10, "only {} spin buttons", spins.len());
    for spin in &spins {
        let spin = spin.accesskit_node();
        let name = spin.label().unwrap_or_default();
        assert!(
            !name.trim().is_empty(),
            "a spin button without a name: {spin:?}"
        );
        assert!(
            spin.numeric_value().is_some_and(f64::is_finite),
            "{name} has no value"
        );
    }
    let duration = h.get_by_role_and_label(Role::SpinButton, "duration");
    let value = duration.accesskit_node().value().unwrap_or_default();
    assert!(
        value.ends_with(" s"),
        "duration's value {value:?} has no unit"
    );
    let doc = duration.accesskit_node().description().unwrap_or_default();
    assert!(
        doc.contains("Allowed:"),
        "duration's description {doc:?} has no range"
    );
    // The pictures: named images whose descriptions carry the numbers, changing with time.
    let pictures = [
        "3D view of the robot",
        "path error plot",
        "torque plot",
        "tilt plot",
        "XY path",
    ];
    let describe = |h: &Harness<'_, SphereLabApp>| -> Vec<String> {
        pictures.iter().map(|p| image_description(h, p)).collect()
    };
    let before = describe(&h);
    for (p, d) in pictures.iter().zip(&before).take(4) {
        assert!(d.contains("t = "), "{p}: {d:?}");
    }
    // The path in words, with where the robot is on it.
    assert!(
        before[4].starts_with("The path in the XY plane: a circle of radius ")
            && before[4].contains("The robot is at X "),
        "{:?}",
        before[4]
    );
    h.get_by_label("Play").click();
    // Descriptions are made afresh every half second of wall time at most: step past it.
    for _ in 0..8 {
        h.run_steps(10);
    }
    let after = describe(&h);
    for ((p, b), a) in pictures.iter().zip(&before).zip(&after) {
        assert_ne!(b, a, "{p}'s description did not change while playing");
    }
    h.get_by_role_and_label(Role::Button, "Pause");
}

#[test]
fn the_printed_designs_pendulum_over_the_top_is_announced() {
    let mut h = linked("preset=fig4-7-printed&play=1");
    let mut said = Vec::new();
    for _ in 0..40 {
        h.run_steps(1);
        if let Some(node) = h.query_by_role(Role::Status) {
            let text = node.accesskit_node().label().unwrap_or_default();
            if !text.is_empty() && said.last() != Some(&text) {
                said.push(text);
            }
        }
    }
    assert!(
        said.iter().any(|s| s.contains("over the top")),
        "announced: {said:?}"
    );
}

#[test]
fn tab_walks_the_panel_in_reading_order_and_is_never_trapped() {
    let mut h = harness(AppOptions::default());
    h.run_steps(3);
    // The panel is 330 points wide; its resize handle is its right edge.
    let panel_right = 320.0;
    let mut visited: Vec<(String, [f64; 2])> = Vec::new();
    for _ in 0..60 {
        h.key_press(egui::Key::Tab);
        h.run_steps(2);
        let Some(now) = focused(&h) else {
            continue;
        };
        if let Some(last) = visited.last() {
            assert_ne!(last, &now, "Tab stayed on {now:?}");
        }
        visited.push(now);
    }
    assert!(visited.len() > 20, "Tab focused only {visited:?}");
    // In the panel, each control is below the one before, or to its right on the same row.
    let panel: Vec<&(String, [f64; 2])> = visited
        .iter()
        .take_while(|(_, [x, _])| *x < panel_right)
        .collect();
    assert!(panel.len() > 10, "{visited:?}");
    for pair in panel.windows(2) {
        let ([x0, y0], [x1, y1]) = (pair[0].1, pair[1].1);
        let reading = y1 > y0 + 2.0 || ((y1 - y0).abs() <= 2.0 && x1 > x0);
        assert!(
            reading,
            "Tab went from {:?} to {:?}, against the reading order",
            pair[0], pair[1]
        );
    }
    // Shift+Tab goes back.
    let here = focused(&h);
    h.key_press_modifiers(egui::Modifiers::SHIFT, egui::Key::Tab);
    h.run_steps(2);
    assert_ne!(focused(&h), here, "Shift+Tab did not move");
}

#[test]
fn single_key_shortcuts_can_be_turned_off() {
    let mut h = harness(AppOptions::default());
    h.run_steps(2);
    h.key_press(egui::Key::H);
    h.run_steps(2);
    let keys = "Single-key shortcuts (letters, punctuation)";
    h.get_by_label(keys).click();
    h.run_steps(2);
    // Escape leaves the ticked box, so that the keys are the shortcuts' again.
    h.key_press(egui::Key::Escape);
    h.run_steps(1);
    h.key_press(egui::Key::Period);
    h.run_steps(2);
    assert_eq!(time(&h), 0.0, "'.' stepped with single-key shortcuts off");
    h.key_press(egui::Key::Space);
    h.run_steps(5);
    assert!(
        h.state().session().is_playing(),
        "Space (a named key) still plays"
    );
}

#[test]
fn the_focused_3d_view_orbits_and_zooms_from_the_keyboard() {
    let mut h = wgpu_harness(AppOptions::default());
    h.run_steps(3);
    h.get_by_role_and_label(Role::Image, "3D view of the robot")
        .focus();
    h.run_steps(2);
    let before = *h.state().view3d().camera();
    h.key_press(egui::Key::ArrowRight);
    h.key_press(egui::Key::Plus);
    h.run_steps(2);
    let after = *h.state().view3d().camera();
    assert_ne!(before.yaw_rad, after.yaw_rad, "→ did not orbit");
    assert!(
        after.distance_m < before.distance_m,
        "+ did not zoom in: {before:?} → {after:?}"
    );
    // The timeline did not take the arrow nor the speed the +: the view did.
    assert_eq!(h.state().session().view_time(), 0.0);
    assert_eq!(h.state().session().speed(), 1.0);
}

/// The plots' numbers as a table a screen reader can browse: opened from beside the XY plot,
/// a row a second up to the view time, another plot chosen by its name.
#[test]
fn the_plots_offer_their_data_as_a_table() {
    let mut h = linked("preset=fig4-7-corrected");
    h.run_steps(2);
    assert!(h.query_by_label("Data table").is_none());
    h.get_by_label("data table").click();
    h.run_steps(2);
    assert!(
        h.query_by_label("Data table").is_some(),
        "the window opened"
    );
    assert!(h.query_by_label("t [s]").is_some());
    assert!(h.query_by_label("e_x = X − X_d [m]").is_some());
    h.get_by_label("Play").click();
    for _ in 0..10 {
        h.run_steps(10);
    }
    h.get_by_label("Pause").click();
    h.run_steps(2);
    let t = time(&h);
    assert!(t > 1.0, "played to {t} s");
    assert!(h.query_by_label("1.000").is_some(), "a row at 1 s");
}
