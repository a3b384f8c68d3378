//! The observer: the plant state, the printed eq. 25, or the model-based observer with its
//! poles; and the RBF network (eqs. 31–33).

use egui::RichText;

use super::Panel;
use crate::sim::model::Model;
use crate::sim::observer::ObserverKind;
use crate::sim::observer::paper::paper_error_eigenvalues;
use crate::sim::simulation::observer_gains;

impl Panel<'_> {
    pub(super) fn observer_ui(&mut self, ui: &mut egui::Ui) {
        let kind = self.draft().observer.kind;
        egui::ComboBox::from_label("observer")
            .selected_text(kind.label())
            .show_ui(ui, |ui| {
                for k in ObserverKind::ALL {
                    if ui.selectable_label(k == kind, k.label()).clicked() {
                        self.session
                            .try_edit("observer.kind", |d| d.observer.kind = k);
                    }
                }
            });
        match kind {
            ObserverKind::TrueState => {
                ui.weak("The controller sees the plant state: the paper's full-state comparisons.");
            }
            ObserverKind::PaperLiteral => {
                let zeros = paper_error_eigenvalues()
                    .iter()
                    .filter(|e| e.norm() < 1e-6)
                    .count();
                ui.colored_label(
                    ui.visuals().warn_fg_color,
                    format!("eq. 25: A − K0Cᵀ keeps {zeros} of 8 eigenvalues at 0 — α and β are not observable this way"),
                );
            }
            ObserverKind::ModelBased => {
                self.poles_ui(ui);
                self.achieved_poles_ui(ui);
            }
        }
        if kind != ObserverKind::TrueState {
            self.rbf_ui(ui);
        }
    }

    /// The observer poles per axis: the shell angle's, and three (complex pairs allowed)
    /// on the shell rate.
    fn poles_ui(&mut self, ui: &mut egui::Ui) {
        for (axis, name) in ["x", "y"].into_iter().enumerate() {
            let title = if axis == 0 {
                "poles, X subsystem"
            } else {
                "poles, Y subsystem"
            };
            ui.label(RichText::new(title).strong());
            let prefix = format!("observer.poles[{axis}]");
            self.num_at(ui, &format!("θ pole {name}"), &format!("{prefix}.theta"));
            for j in 0..3 {
                ui.horizontal(|ui| {
                    let rate = format!("{prefix}.rate[{j}]");
                    self.num_at(
                        ui,
                        &format!("rate pole {} {name}", j + 1),
                        &format!("{rate}[0]"),
                    );
                    self.num_at(ui, &format!("im {} {name}", j + 1), &format!("{rate}[1]"));
                });
            }
            self.error_below(ui, &format!("{prefix}.rate"));
        }
    }

    /// The gains the poles give, and the eigenvalues the observer error actually has.
    fn achieved_poles_ui(&mut self, ui: &mut egui::Ui) {
        let gains = match observer_gains(self.draft()) {
            Ok(gains) => gains,
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, e.to_string());
                return;
            }
        };
        let lin =
            Model::new(self.draft().nominal_params(), self.draft().input_map).linearize_at_rest();
        for (axis, gain) in ["X", "Y"].iter().zip(gains) {
            let eig = gain.error_eigenvalues(&lin);
            let text: Vec<String> = eig
                .iter()
                .map(|e| {
                    if e.im.abs() < 1e-9 {
                        format!("{:.3}", e.re)
                    } else {
                        format!("{:.3}{:+.3}i", e.re, e.im)
                    }
                })
                .collect();
            ui.weak(format!(
                "{axis}: L_θ = {:.3}, L_ω = [{:.3}, {:.3}, {:.3}]",
                gain.l_angle, gain.l_rate[0], gain.l_rate[1], gain.l_rate[2]
            ));
            let stable = eig.iter().all(|e| e.re < 0.0);
            let (color, verdict) = if stable {
                (ui.visuals().weak_text_color(), "")
            } else {
                (
                    ui.visuals().error_fg_color,
                    " — NOT all in the left half plane",
                )
            };
            ui.colored_label(
                color,
                format!("   achieved eigenvalues {}{verdict}", text.join(", ")),
            );
        }
    }

    fn rbf_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("RBF network (eqs. 31–33)").strong());
        self.switch_at(ui, "enabled", "observer.rbf.enabled");
        let mut nodes = self.draft().observer.rbf.nodes as u32;
        ui.horizontal(|ui| {
            ui.label("nodes");
            if ui
                .add(egui::DragValue::new(&mut nodes).speed(0.2))
                .on_hover_text("Gaussian nodes per axis; paper: 18; allowed 1–64")
                .changed()
            {
                self.session.try_edit("observer.rbf.nodes", |s| {
                    s.observer.rbf.nodes = nodes as usize
                });
            }
        });
        self.error_below(ui, "observer.rbf.nodes");
        self.num_at(ui, "width η", "observer.rbf.width");
        self.num_at(ui, "learning rate γ", "observer.rbf.learning_rate");
        self.num_at(ui, "σ-modification", "observer.rbf.sigma");
        self.switch_at(ui, "filter 1/(s + p)", "observer.rbf.filter");
        self.num_at(ui, "filter pole p", "observer.rbf.filter_pole_radps");
    }
}
