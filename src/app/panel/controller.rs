//! The control law: eq. 52's sliding mode control, the tilt cascade or feedback
//! linearization, the torque limit and the safety layer.

use egui::{Color32, RichText};

use super::Panel;
use crate::sim::control::{ControllerKind, Switching, ZetaChoice};
use crate::sim::hardware::{ENCODER_COUNTS, MAX_DELAY_PERIODS};

const WHY_CASCADE: &str = "Eq. 52 computes the acceleration each axis should have; instead of \
    dividing by J, the cascade asks the pendulum for the tilt that holds it (never more than the \
    tilt limit) and a second sliding-mode loop makes the pendulum follow that tilt. The swing is \
    damped and the pendulum stays down; the price is millimetres of tracking error where eq. 52 \
    gets micrometres.";

impl Panel<'_> {
    pub(super) fn controller_ui(&mut self, ui: &mut egui::Ui) {
        let kind = self.draft().controller.kind;
        egui::ComboBox::from_label("control law")
            .selected_text(kind.label())
            .show_ui(ui, |ui| {
                for k in ControllerKind::ALL {
                    if ui.selectable_label(k == kind, k.label()).clicked() {
                        self.session
                            .try_edit("controller.kind", |d| d.controller.kind = k);
                    }
                }
            });
        match kind {
            ControllerKind::Smc => self.smc_ui(ui),
            ControllerKind::TiltCascade => self.cascade_ui(ui),
            ControllerKind::FeedbackLinearization => {
                self.pair_at(ui, "K_p", "controller.fl.kp");
                self.pair_at(ui, "K_d", "controller.fl.kd");
            }
        }
        self.num_at(ui, "torque limit", "controller.torque_limit_nm");
        if kind != ControllerKind::TiltCascade {
            self.safety_ui(ui);
        }
        self.sampling_ui(ui);
    }

    /// The digital controller: period, measurement delay and encoders (`hardware.rs`).
    fn sampling_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("digital controller (beyond the paper)").strong());
        self.num_at(ui, "period", "sampling.period_secs");
        let sampling = self.draft().sampling;
        let mut delay = sampling.delay_periods;
        let mut counts = sampling.encoder_counts;
        ui.horizontal(|ui| {
            ui.label("delay");
            let delay_changed = ui
                .add(
                    egui::DragValue::new(&mut delay)
                        .speed(0.1)
                        .suffix(" periods"),
                )
                .on_hover_text(format!(
                    "Measurement delay in whole controller periods; allowed 0–{MAX_DELAY_PERIODS}"
                ))
                .changed();
            ui.label("encoders");
            let counts_changed = ui
                .add(
                    egui::DragValue::new(&mut counts)
                        .speed(16.0)
                        .suffix(" counts/rev"),
                )
                .on_hover_text(format!(
                    "Counts per revolution of the shell encoders; 0 reads the angles exactly, \
                     otherwise {}–{}",
                    ENCODER_COUNTS.start(),
                    ENCODER_COUNTS.end()
                ))
                .changed();
            if delay_changed || counts_changed {
                self.session.try_edit("sampling", |d| {
                    d.sampling.delay_periods = delay;
                    d.sampling.encoder_counts = counts;
                });
            }
        });
        self.error_below(ui, "sampling.delay_periods");
        self.error_below(ui, "sampling.encoder_counts");
        if sampling.is_ideal() {
            ui.weak("continuous, on exact readings: the paper's controller");
        }
    }

    /// The J guard and the acceleration clip (for the laws that divide by J).
    fn safety_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("safety").strong());
        self.switch_at(ui, "J guard", "controller.safety.j_guard");
        self.num_at(ui, "j_min", "controller.safety.j_min");
        self.switch_at(ui, "acceleration clip", "controller.safety.accel_clip");
        self.num_at(ui, "max accel.", "controller.safety.accel_max_mps2");
    }

    fn cascade_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new(WHY_CASCADE).small());
        ui.label(RichText::new("outer loop: eq. 52's demand, ζ = I").strong());
        self.surface_gains_ui(ui, "controller.cascade");
        self.num_at(ui, "ε", "controller.cascade.boundary_layer");
        ui.label(RichText::new("inner loop: the tilt, σ = δ̇ − δ̇_d + λ_δ(δ − δ_d)").strong());
        for (label, name) in [
            ("λ_δ", "tilt_lambda"),
            ("γ_δ", "tilt_gamma"),
            ("k_δ", "tilt_k"),
            ("ε_δ", "tilt_boundary_layer"),
        ] {
            self.num_at(ui, label, &format!("controller.cascade.{name}"));
        }
        ui.weak(format!(
            "tilt limit δ_max = {:.2} rad (Reference section); no J is inverted, so the J guard and the acceleration clip do not apply",
            self.draft().max_tilt_rad
        ));
    }

    fn smc_ui(&mut self, ui: &mut egui::Ui) {
        self.surface_gains_ui(ui, "controller.smc");
        let zeta = self.draft().controller.smc.zeta.choice;
        egui::ComboBox::from_label("ζ")
            .selected_text(zeta.label())
            .show_ui(ui, |ui| {
                for z in ZetaChoice::ALL {
                    if ui.selectable_label(z == zeta, z.label()).clicked() {
                        self.session.try_edit("controller.smc.zeta.choice", |d| {
                            d.controller.smc.zeta.choice = z
                        });
                    }
                }
            });
        if zeta == ZetaChoice::Printed {
            ui.colored_label(
                Color32::from_rgb(230, 140, 40),
                "printed ζ is not symmetric: γζ⁻¹ = [[20, −20], [4, 4]] couples the axes",
            );
        }
        if zeta == ZetaChoice::Custom {
            for (i, label) in ["a", "b", "c"].into_iter().enumerate() {
                self.num_at(ui, label, &format!("controller.smc.zeta.custom[{i}]"));
            }
            self.error_below(ui, "controller.smc.zeta.custom");
        }
        let switching = self.draft().controller.smc.switching;
        ui.horizontal(|ui| {
            ui.label("switching");
            for (sw, label) in [(Switching::Tanh, "tanh(S/ε)"), (Switching::Sign, "sgn(S)")] {
                if ui.selectable_label(sw == switching, label).clicked() {
                    self.session.try_edit("controller.smc.switching", |d| {
                        d.controller.smc.switching = sw
                    });
                }
            }
        });
        if switching == Switching::Tanh {
            self.num_at(ui, "ε", "controller.smc.boundary_layer");
        }
    }
}
