//! Initial conditions of the plant and of the observer's estimate.

use super::Panel;

impl Panel<'_> {
    pub(super) fn initial_ui(&mut self, ui: &mut egui::Ui) {
        self.pair_at(ui, "position G(0)", "initial.position_m");
        self.pair_at(ui, "velocity Ġ(0)", "initial.velocity_mps");
        self.pair_at(ui, "pendulum tilt δ(0)", "initial.tilt_rad");
        self.pair_at(ui, "tilt rate dδ/dt(0)", "initial.tilt_rate_radps");
        self.pair_at(ui, "estimate error in δ", "initial.estimate_tilt_error_rad");
        self.pair_at(
            ui,
            "estimate error in dδ/dt",
            "initial.estimate_tilt_rate_error_radps",
        );
        self.pair_at(
            ui,
            "estimate error Ĝ − G",
            "initial.estimate_position_error_m",
        );
    }
}
