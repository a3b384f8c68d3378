//! The reference path, its feasibility on this robot, and the speed governor.

use egui::RichText;

use super::Panel;
use crate::sim::reference::{PathShape, drawn};

impl Panel<'_> {
    pub(super) fn reference_ui(&mut self, ui: &mut egui::Ui) {
        let shape = self.draft().reference.shape;
        egui::ComboBox::from_label("path")
            .selected_text(shape.label())
            .show_ui(ui, |ui| {
                for s in PathShape::ALL {
                    if ui.selectable_label(s == shape, s.label()).clicked() {
                        self.session
                            .try_edit("reference.shape", |d| d.reference.shape = s);
                    }
                }
            });
        match shape {
            PathShape::Line => {
                self.num_at(ui, "line speed", "reference.line_speed_mps");
                self.num_at(ui, "heading", "reference.line_heading_rad");
            }
            PathShape::Drawn => {
                let points = &self.draft().reference.drawn;
                let text = if drawn::check(points).is_ok() {
                    format!(
                        "{} points, {:.2} m a lap; “draw a path” on the XY plot draws another",
                        points.len(),
                        drawn::perimeter(points)
                    )
                } else {
                    "Draw a path on the XY plot with “draw a path”.".to_string()
                };
                ui.weak(text);
                self.num_at(ui, "rate ω", "reference.angular_rate_radps");
            }
            _ => {
                self.num_at(ui, "size A", "reference.size_m");
                self.num_at(ui, "rate ω", "reference.angular_rate_radps");
            }
        }
        self.switch_at(ui, "soft start", "reference.soft_start");
        if self.draft().reference.soft_start {
            self.num_at(ui, "blend time", "reference.soft_start_secs");
        }
        self.feasibility_ui(ui);
        self.governor_ui(ui);
    }

    /// What the path demands against what the robot holds at the tilt limit, with the fixes.
    fn feasibility_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("feasibility").strong());
        self.num_at(ui, "tilt limit δ_max", "max_tilt_rad");
        let f = *self.session.simulation().feasibility();
        let color = if f.feasible() {
            ui.visuals().text_color()
        } else {
            ui.visuals().warn_fg_color
        };
        ui.colored_label(color, f.summary());
        ui.weak(format!("Plant spread: {}.", f.spread_summary()));
        if f.feasible() {
            return;
        }
        ui.horizontal_wrapped(|ui| {
            if let Some(rate) = f.max_rate_radps {
                // A little below the limit, so the feedback has room.
                let slower = (0.95 * rate * 100.0).floor() / 100.0;
                if slower > 0.0
                    && ui
                        .button(format!("use ω = {slower:.2} rad/s"))
                        .on_hover_text("Slow the path down to what the robot can hold")
                        .clicked()
                {
                    self.session.try_edit("reference.angular_rate_radps", |d| {
                        d.reference.angular_rate_radps = slower
                    });
                }
            }
            if !self.draft().reference.governor.enabled
                && ui
                    .button("use the speed governor")
                    .on_hover_text("Let the desired point slow down where the path asks too much")
                    .clicked()
            {
                self.session.try_edit("reference.governor.enabled", |d| {
                    d.reference.governor.enabled = true
                });
            }
        });
    }

    fn governor_ui(&mut self, ui: &mut egui::Ui) {
        self.switch_at(ui, "speed governor", "reference.governor.enabled");
        if !self.draft().reference.governor.enabled {
            return;
        }
        self.num_at(ui, "acceleration share", "reference.governor.accel_share");
        self.num_at(ui, "lag for half speed", "reference.governor.lag_m");
        self.num_at(ui, "rate filter", "reference.governor.bandwidth_radps");
    }
}
