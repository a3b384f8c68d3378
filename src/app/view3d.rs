//! The place of the 3D view (wgpu shell and pendulum). Until it lands, a framed top-down
//! sketch keeps the layout and shows where the robot is relative to its reference.

use egui::{Color32, Stroke, StrokeKind, Vec2};

use crate::sim::Simulation;

pub fn view3d_ui(ui: &mut egui::Ui, sim: &Simulation) {
    let size = ui.available_size().max(Vec2::splat(1.0));
    let (rect, _) = ui.allocate_exact_size(size, egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let visuals = ui.visuals();
    painter.rect_stroke(
        rect,
        4.0,
        visuals.widgets.noninteractive.bg_stroke,
        StrokeKind::Inside,
    );
    painter.text(
        rect.left_top() + Vec2::new(8.0, 6.0),
        egui::Align2::LEFT_TOP,
        "3D view (wgpu) — top-down sketch until it lands",
        egui::FontId::proportional(12.0),
        visuals.weak_text_color(),
    );
    let Some(record) = sim.records().last() else {
        return;
    };
    // Robot-centred, 1 m ≈ a quarter of the shorter side.
    let scale = 0.25 * rect.width().min(rect.height()).max(1.0);
    let centre = rect.center();
    let to_screen = |p: nalgebra::Vector2<f64>| {
        let d = (p - record.position) * scale as f64;
        centre + Vec2::new(d.x as f32, -d.y as f32)
    };
    let radius = (sim.scenario().plant.shell_radius_m as f32 * scale).max(2.0);
    let desired = to_screen(record.reference_pos);
    painter.line_segment(
        [centre, desired],
        Stroke::new(1.0, Color32::from_rgb(220, 80, 80)),
    );
    painter.circle_stroke(
        desired,
        4.0,
        Stroke::new(1.5, Color32::from_rgb(220, 80, 80)),
    );
    painter.circle(
        centre,
        radius,
        Color32::from_rgba_unmultiplied(90, 140, 220, 60),
        Stroke::new(1.5, Color32::from_rgb(90, 140, 220)),
    );
    let tilt = record.tilt();
    let h = sim.scenario().plant.pendulum_length_m as f32 * scale;
    // NOTES §7: the bob sits at (h sin δx, −h sin δy) from the shell centre.
    let bob = centre + Vec2::new(h * tilt.x.sin() as f32, h * tilt.y.sin() as f32);
    painter.line_segment(
        [centre, bob],
        Stroke::new(2.0, Color32::from_rgb(240, 170, 60)),
    );
    painter.circle_filled(
        bob,
        (radius * 0.25).max(2.0),
        Color32::from_rgb(240, 170, 60),
    );
}
