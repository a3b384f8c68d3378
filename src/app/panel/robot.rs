//! The plant (section 6), the nominal model the observer and controller assume, and the
//! input map (eq. 16).

use egui::RichText;

use super::Panel;
use crate::sim::capacity;
use crate::sim::model::{Model, State};
use crate::sim::params::InputMap;
use crate::sim::world::{MAX_PUSHES, PushConfig};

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
        self.world_ui(ui);
    }

    /// The floor (eqs. W1–W3) and the scheduled pushes.
    fn world_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("floor and pushes (beyond the paper)").strong());
        self.num_at(ui, "slope σ", "world.slope_rad");
        self.num_at(ui, "downhill towards", "world.downhill_heading_rad");
        self.num_at(ui, "rolling C_rr", "world.rolling_coulomb");
        self.num_at(ui, "rolling c_v", "world.rolling_viscous_nspm");
        let draft = self.draft();
        let steepest = capacity::steepest_held_slope(
            &Model::new(draft.plant, draft.input_map),
            draft.max_tilt_rad,
        );
        ui.weak(format!(
            "stands still on slopes up to {steepest:.3} rad ({:.1}°) with the tilt limit {:.2} rad; \
             the controller's model knows neither slope nor resistance",
            steepest.to_degrees(),
            draft.max_tilt_rad
        ));
        let pushes = self.draft().world.pushes.len();
        for k in 0..pushes {
            ui.horizontal(|ui| {
                ui.label(format!("push {}", k + 1));
                if ui
                    .small_button("×")
                    .on_hover_text("Remove this push")
                    .clicked()
                {
                    self.session.try_edit("world.pushes", |d| {
                        d.world.pushes.remove(k);
                    });
                }
            });
            if k >= self.draft().world.pushes.len() {
                break;
            }
            let path = |name: &str| format!("world.pushes[{k}].{name}");
            self.num_at(ui, "at", &path("time_secs"));
            self.num_at(ui, "towards", &path("heading_rad"));
            self.num_at(ui, "impulse", &path("impulse_ns"));
            self.num_at(ui, "over", &path("duration_secs"));
        }
        if pushes < MAX_PUSHES
            && ui
                .button("Add push")
                .on_hover_text("A horizontal push on the shell's centre, scheduled in the scenario")
                .clicked()
        {
            self.session.try_edit("world.pushes", |d| {
                let after = d.world.pushes.last().map_or(8.0, |p| p.time_secs + 2.0);
                d.world.pushes.push(PushConfig {
                    time_secs: after.min(d.duration_secs),
                    ..PushConfig::default()
                });
            });
        }
        self.error_below(ui, "world.pushes");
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
            capacity::capacity(&model, tilt_limit),
            tilt_limit,
            capacity::capacity(&model, std::f64::consts::FRAC_PI_2)
        ));
        if map == InputMap::Motor {
            ui.weak(WHY_MOTOR_IS_LIMITED);
            self.switch_at(ui, "motor's limits and lag", "motor.enabled");
            if self.draft().motor.enabled {
                self.num_at(ui, "stall torque", "motor.stall_torque_nm");
                self.num_at(ui, "no-load speed", "motor.no_load_speed_radps");
                self.num_at(ui, "current limit", "motor.torque_limit_nm");
                self.num_at(ui, "lag T", "motor.time_constant_secs");
            } else {
                ui.weak("an ideal torque source, as the paper assumes");
            }
            self.error_below(ui, "motor.enabled");
        }
    }
}
