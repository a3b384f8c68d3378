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
                        self.session.try_edit("reference.shape", |d| {
                            d.reference.shape = s;
                            if s == PathShape::Driven {
                                // The stick sets the pace and the drive bounds the
                                // acceleration; the desired point starts at the robot.
                                d.reference.governor.enabled = false;
                                d.reference.soft_start = false;
                            }
                        });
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
            PathShape::Driven => {
                self.drive_ui(ui);
                self.feasibility_ui(ui);
                return;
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
            let paced = self.draft().reference.shape != PathShape::Driven;
            if paced
                && !self.draft().reference.governor.enabled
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

    /// Drive mode: how to steer, the top speed and acceleration share, the moves recorded.
    fn drive_ui(&mut self, ui: &mut egui::Ui) {
        ui.weak(
            "Steer with the arrow keys or WASD, a gamepad's stick, or the joystick in the 3D \
             view's corner: up is +Y, right +X.",
        );
        self.num_at(ui, "top speed", "reference.drive.max_speed_mps");
        self.num_at(ui, "acceleration share", "reference.drive.accel_share");
        let drive = self
            .session
            .simulation()
            .drive()
            .map(|d| (d.bounds(), d.bandwidth_radps()));
        if let Some(((accel, _, _), bandwidth)) = drive {
            ui.weak(format!(
                "The desired point asks for at most {accel:.2} m/s² whatever the stick does \
                 (filter bandwidth {bandwidth:.2} rad/s)."
            ));
        }
        let moves = self.draft().reference.drive.commands.len();
        ui.horizontal_wrapped(|ui| {
            ui.label(format!("{moves} stick moves recorded"));
            if moves > 0
                && ui
                    .button("forget them")
                    .on_hover_text("Start over without the recorded drive")
                    .clicked()
            {
                self.session.try_edit("reference.drive.commands", |d| {
                    d.reference.drive.commands.clear()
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
