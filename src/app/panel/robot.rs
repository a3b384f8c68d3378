//! The plant (section 6), the nominal model the observer and controller assume, and the
//! input map (eq. 16).

use egui::RichText;

use super::Panel;
use crate::sim::feasibility;
use crate::sim::model::{Model, State};
use crate::sim::params::InputMap;

const WHY_MOTOR_IS_LIMITED: &str = "With a motor between shell and pendulum only the pendulum's \
    weight pushes the shell: at most about 1 m/s² with the pendulum horizontal, and J vanishes at \
    a tilt of ±π/3, where eq. 52 loses its grip.";

impl Panel<'_> {
    pub(super) fn robot_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("plant (section 6)").strong());
        self.num_at(ui, "Ms", "plant.shell_mass_kg");
        self.num_at(ui, "Mp", "plant.pendulum_mass_kg");
        self.num_at(ui, "ρ", "plant.shell_radius_m");
        self.num_at(ui, "h", "plant.pendulum_length_m");
        self.num_at(ui, "g", "plant.gravity_mps2");
        let p = self.draft().plant;
        ui.weak(format!(
            "Is = ⅔ Ms ρ² = {:.5} kg·m², Ip = Mp h²/12 + Mp (h/2)² = {:.5} kg·m² (eq. 12)",
            p.shell_inertia(),
            p.pendulum_inertia()
        ));
        ui.label(RichText::new("nominal model (observer and controller)").strong());
        self.num_at(ui, "Ms mismatch", "nominal_mismatch.shell_mass_pct");
        self.num_at(ui, "Mp mismatch", "nominal_mismatch.pendulum_mass_pct");
        self.num_at(ui, "ρ mismatch", "nominal_mismatch.shell_radius_pct");
        self.num_at(ui, "h mismatch", "nominal_mismatch.pendulum_length_pct");
        self.input_map_ui(ui);
    }

    /// The input map, and what the robot can do with it.
    fn input_map_ui(&mut self, ui: &mut egui::Ui) {
        let map = self.draft().input_map;
        egui::ComboBox::from_label("input map")
            .selected_text(map.label())
            .show_ui(ui, |ui| {
                for m in InputMap::ALL {
                    if ui
                        .selectable_label(m == map, m.label())
                        .on_hover_text(m.description())
                        .clicked()
                    {
                        self.session.try_edit("input_map", |d| d.input_map = m);
                    }
                }
            })
            .response
            .on_hover_text(map.description());
        let model = Model::new(self.draft().plant, map);
        let j = model.output_dynamics(&State::zeros()).j;
        let tilt_limit = self.draft().max_tilt_rad;
        ui.weak(format!(
            "at rest J = diag({:.3}, {:.3}) m/s² per N·m; holds {:.2} m/s² at the tilt limit {:.2} rad, {:.2} m/s² with the pendulum horizontal",
            j.x,
            j.y,
            feasibility::capacity(&model, tilt_limit),
            tilt_limit,
            feasibility::capacity(&model, std::f64::consts::FRAC_PI_2)
        ));
        if map == InputMap::Motor {
            ui.weak(WHY_MOTOR_IS_LIMITED);
        }
    }
}
