//! Measurement noise (section 6).

use super::Panel;

impl Panel<'_> {
    pub(super) fn noise_ui(&mut self, ui: &mut egui::Ui) {
        self.switch_at(ui, "measurement noise", "noise.enabled");
        self.num_at(ui, "power", "noise.power");
        self.num_at(ui, "sample time", "noise.sample_time_secs");
        self.num_at(ui, "filter τ", "noise.filter_time_constant_secs");
        let mut seed = self.draft().noise.seed;
        ui.horizontal(|ui| {
            ui.label("seed");
            if ui
                .add(egui::DragValue::new(&mut seed).speed(1.0))
                .on_hover_text("Same seed, same run")
                .changed()
            {
                self.session.try_edit("noise.seed", |s| s.noise.seed = seed);
            }
        });
        let noise = &self.draft().noise;
        ui.weak(format!(
            "filtered standard deviation ≈ {:.4} rad on θ and φ ({:.4} m in position)",
            noise.filtered_std(),
            noise.filtered_std() * self.draft().plant.shell_radius_m
        ));
    }
}
