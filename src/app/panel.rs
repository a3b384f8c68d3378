//! The side panel (one section per function), the status bar with diagnostics and metrics,
//! and the help and JSON windows.

use egui::{Color32, RichText};

use super::{Level, SphereLabApp, clock, link};
use crate::sim::Scenario;
use crate::sim::control::{ControllerKind, Switching, ZetaChoice};
use crate::sim::export::write_csv;
use crate::sim::feasibility;
use crate::sim::model::Model;
use crate::sim::observer::ObserverKind;
use crate::sim::observer::paper::paper_error_eigenvalues;
use crate::sim::params::InputMap;
use crate::sim::presets::PRESETS;
use crate::sim::record::EventKind;
use crate::sim::reference::PathShape;
use crate::sim::simulation::observer_gains;

const WHY_PRINTED_FAILS: &str = "Why the printed design fails: the robot starts 0.5–2 m from the \
    reference, so eq. 52 asks for far more than 10 N·m and both torques saturate. The pendulum is \
    light (0.015 kg·m² about the shell centre), so 10 N·m throws it over the top within 0.1 s. With \
    the pendulum upright J = 0 and eq. 52 divides by it; and ζ = [[1, ½], [−1, ½]] is not symmetric, \
    so γζ⁻¹ drives one axis with the other's error — under saturation the wrong way. The Lyapunov \
    argument (eqs. 51–57) needs sym(ζ)γζ⁻¹ positive definite; for the printed gains it is not. \
    The printed observer (eq. 25) integrates the measured rates into the pendulum angles and \
    cannot see them at all. Corrected presets use ζ = I, a model-based observer, a soft start, a \
    J guard and an acceleration clip.";

const WHY_MOTOR_IS_LIMITED: &str = "With a motor between shell and pendulum only the pendulum's \
    weight pushes the shell: at most about 1 m/s² with the pendulum horizontal, and J vanishes at \
    a tilt of ±π/3, where eq. 52 loses its grip.";

const WHY_CASCADE: &str = "Eq. 52 computes the acceleration each axis should have; instead of \
    dividing by J, the cascade asks the pendulum for the tilt that holds it (never more than the \
    tilt limit) and a second sliding-mode loop makes the pendulum follow that tilt. The swing is \
    damped and the pendulum stays down; the price is millimetres of tracking error where eq. 52 \
    gets micrometres.";

fn drag_speed(v: f64) -> f64 {
    (v.abs() * 0.01).clamp(1e-4, 10.0)
}

fn allowed(path: &str, draft: &Scenario) -> String {
    draft
        .numeric_fields()
        .into_iter()
        .find(|(f, _)| f.path == path)
        .map(|(f, _)| format!("allowed: {}", f.range))
        .unwrap_or_default()
}

impl SphereLabApp {
    /// A number with its unit, named by its path in the core's field table
    /// ([`Scenario::field_mut`]): value, range and validation come from there, so the path is
    /// written once. A rejected value shows the core's message below it.
    fn num_at(&mut self, ui: &mut egui::Ui, label: &str, unit: &str, tip: &str, path: &str) {
        let Some(mut v) = self.draft.field_mut(path).map(|v| *v) else {
            ui.colored_label(ui.visuals().error_fg_color, format!("no field {path}"));
            return;
        };
        let speed = drag_speed(v);
        let changed = ui
            .horizontal(|ui| {
                let name = ui.label(label);
                let mut value = egui::DragValue::new(&mut v).speed(speed).max_decimals(6);
                if !unit.is_empty() {
                    value = value.suffix(format!(" {unit}"));
                }
                let draft = &self.draft;
                ui.add(value)
                    .labelled_by(name.id)
                    .on_hover_ui(|ui| {
                        ui.label(tip);
                        ui.weak(format!("{path} — {}", allowed(path, draft)));
                    })
                    .changed()
            })
            .inner;
        if changed {
            self.try_edit(path, |s| {
                if let Some(field) = s.field_mut(path) {
                    *field = v;
                }
            });
        }
        self.error_below(ui, path);
    }

    /// The sliding-surface gains λ, γ, k of eqs. 46–50 per axis, under `prefix`
    /// (`controller.smc` or `controller.cascade`); `paper` adds the printed values to the tips.
    fn surface_gains_ui(&mut self, ui: &mut egui::Ui, prefix: &str, paper: bool) {
        let gains = [
            (
                "λ",
                "1/s",
                "Sliding surface S = ė + λe (eq. 46)",
                "lambda",
                "50",
            ),
            ("γ", "1/s", "Reaching gain (eq. 48)", "gamma", "40, 4"),
            ("k", "m/s²", "Switching gain (eq. 50)", "k", "0.1"),
        ];
        for (symbol, unit, tip, name, printed) in gains {
            let tip = if paper {
                format!("{tip}; paper: {printed}")
            } else {
                tip.to_string()
            };
            for (axis, i) in [("x", 0), ("y", 1)] {
                let path = format!("{prefix}.{name}[{i}]");
                self.num_at(ui, &format!("{symbol} {axis}"), unit, &tip, &path);
            }
        }
    }

    /// The same number for the X and Y axes.
    fn pair_at(&mut self, ui: &mut egui::Ui, label: &str, unit: &str, tip: &str, paths: [&str; 2]) {
        self.num_at(ui, &format!("{label} x"), unit, tip, paths[0]);
        self.num_at(ui, &format!("{label} y"), unit, tip, paths[1]);
    }

    fn error_below(&self, ui: &mut egui::Ui, path: &str) {
        let Some((field, message)) = &self.field_error else {
            return;
        };
        let related = field == path
            || field.starts_with(&format!("{path}["))
            || path.starts_with(&format!("{field}["));
        if related {
            ui.colored_label(ui.visuals().error_fg_color, format!("rejected: {message}"));
        }
    }

    fn flag(
        &mut self,
        ui: &mut egui::Ui,
        label: &str,
        tip: &str,
        path: &str,
        get: fn(&mut Scenario) -> &mut bool,
    ) {
        let mut v = *get(&mut self.draft);
        if ui.checkbox(&mut v, label).on_hover_text(tip).changed() {
            self.try_edit(path, |s| *get(s) = v);
        }
    }

    pub(super) fn panel_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Sphere Lab");
        self.presets_ui(ui);
        self.simulation_ui(ui);
        type Section = fn(&mut SphereLabApp, &mut egui::Ui);
        let sections: [(&str, bool, Section); 8] = [
            ("Compare variants", false, Self::compare_ui),
            ("Reference", false, Self::reference_ui),
            ("Initial conditions", false, Self::initial_ui),
            ("Robot", false, Self::robot_ui),
            ("Controller", true, Self::controller_ui),
            ("Observer", false, Self::observer_ui),
            ("Noise", false, Self::noise_ui),
            ("Export and share", false, Self::export_ui),
        ];
        for (title, open, section) in sections {
            egui::CollapsingHeader::new(title)
                .default_open(open)
                .show(ui, |ui| section(self, ui));
        }
    }

    fn presets_ui(&mut self, ui: &mut egui::Ui) {
        let current = self.preset.clone();
        let title = current
            .as_deref()
            .and_then(|name| PRESETS.iter().find(|p| p.name == name))
            .map_or("custom scenario", |p| p.title);
        let mut chosen = None;
        egui::ComboBox::from_label("preset")
            .selected_text(title)
            .width(ui.available_width() - 60.0)
            .height(600.0)
            .show_ui(ui, |ui| {
                for p in PRESETS {
                    if ui
                        .selectable_label(current.as_deref() == Some(p.name), p.title)
                        .clicked()
                    {
                        chosen = Some(p.name);
                    }
                }
            });
        if let Some(name) = chosen {
            self.load_preset(name);
        }
        if !self.draft.description.is_empty() {
            ui.label(RichText::new(&self.draft.description).small());
        }
    }

    fn simulation_ui(&mut self, ui: &mut egui::Ui) {
        ui.separator();
        ui.horizontal_wrapped(|ui| {
            let label = if self.clock.playing { "Pause" } else { "Play" };
            if ui.button(label).on_hover_text("Space").clicked() {
                self.clock.playing = !self.clock.playing;
            }
            for (text, secs) in [("+1 ms", 0.001), ("+10 ms", 0.01), ("+100 ms", 0.1)] {
                if ui
                    .button(text)
                    .on_hover_text("Step and pause (. steps 1 ms, , steps 100 ms)")
                    .clicked()
                {
                    self.step_by(secs);
                }
            }
            if ui
                .button("Reset")
                .on_hover_text("R: back to t = 0")
                .clicked()
            {
                self.reset();
            }
        });
        ui.horizontal(|ui| {
            ui.add(
                egui::Slider::new(&mut self.clock.speed, clock::SPEED_RANGE)
                    .logarithmic(true)
                    .suffix("×")
                    .text("speed"),
            );
            ui.checkbox(&mut self.looping, "loop");
        });
        let t = self.sim.time();
        ui.label(format!(
            "t = {t:.3} s of {:.1} s",
            self.sim.scenario().duration_secs
        ));
        self.num_at(
            ui,
            "duration",
            "s",
            "Simulated time (restarts the run)",
            "duration_secs",
        );
        self.num_at(
            ui,
            "step dt",
            "s",
            "Integration and sampling step; the paper samples at 1 ms (restarts)",
            "dt_secs",
        );
        ui.weak("Controller and metrics changes apply live; everything else restarts the run.");
    }

    fn reference_ui(&mut self, ui: &mut egui::Ui) {
        let shape = self.draft.reference.shape;
        egui::ComboBox::from_label("path")
            .selected_text(shape.label())
            .show_ui(ui, |ui| {
                for s in PathShape::ALL {
                    if ui.selectable_label(s == shape, s.label()).clicked() {
                        self.try_edit("reference.shape", |d| d.reference.shape = s);
                    }
                }
            });
        if shape == PathShape::Line {
            self.num_at(
                ui,
                "line speed",
                "m/s",
                "Speed along the line",
                "reference.line_speed_mps",
            );
            self.num_at(
                ui,
                "heading",
                "rad",
                "Direction of the line from +X towards +Y",
                "reference.line_heading_rad",
            );
        } else {
            self.num_at(
                ui,
                "size A",
                "m",
                "Radius / half-width (eq. 61: A = 1)",
                "reference.size_m",
            );
            self.num_at(
                ui,
                "rate ω",
                "rad/s",
                "Angular rate (eq. 61: ω = 1)",
                "reference.angular_rate_radps",
            );
        }
        self.flag(ui, "soft start", "Begin at the robot's position and velocity and blend into the path (degree-7, continuous up to jerk)", "reference.soft_start", |s| &mut s.reference.soft_start);
        if self.draft.reference.soft_start {
            self.num_at(
                ui,
                "blend time",
                "s",
                "Duration of the soft start",
                "reference.soft_start_secs",
            );
        }
        self.feasibility_ui(ui);
        self.governor_ui(ui);
    }

    /// What the path demands against what the robot holds at the tilt limit, with the fixes.
    fn feasibility_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("feasibility").strong());
        self.num_at(
            ui,
            "tilt limit δ_max",
            "rad",
            "Largest pendulum tilt the robot may use: the feasibility check, the speed governor and the tilt cascade keep within it",
            "max_tilt_rad",
        );
        let f = *self.sim.feasibility();
        let color = if f.feasible() {
            ui.visuals().text_color()
        } else {
            ui.visuals().warn_fg_color
        };
        ui.colored_label(color, f.summary());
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
                    self.try_edit("reference.angular_rate_radps", |d| {
                        d.reference.angular_rate_radps = slower
                    });
                }
            }
            if !self.draft.reference.governor.enabled
                && ui
                    .button("use the speed governor")
                    .on_hover_text("Let the desired point slow down where the path asks too much")
                    .clicked()
            {
                self.try_edit("reference.governor.enabled", |d| {
                    d.reference.governor.enabled = true
                });
            }
        });
    }

    fn governor_ui(&mut self, ui: &mut egui::Ui) {
        self.flag(
            ui,
            "speed governor",
            "Advance the desired point along the path by a progress variable, slower where the path would ask for more acceleration than the robot holds or when the robot falls behind (continuous up to jerk)",
            "reference.governor.enabled",
            |s| &mut s.reference.governor.enabled,
        );
        if !self.draft.reference.governor.enabled {
            return;
        }
        let fields = [
            (
                "acceleration share",
                "",
                "Share of the capacity at the tilt limit the path may ask for; the rest is left to the feedback",
                "accel_share",
            ),
            (
                "lag for half speed",
                "m",
                "Distance between robot and desired point at which the governor halves the speed",
                "lag_m",
            ),
            (
                "rate filter",
                "rad/s",
                "Bandwidth of the third-order filter that smooths the speed",
                "bandwidth_radps",
            ),
        ];
        for (label, unit, tip, name) in fields {
            self.num_at(ui, label, unit, tip, &format!("reference.governor.{name}"));
        }
    }

    fn initial_ui(&mut self, ui: &mut egui::Ui) {
        self.pair_at(
            ui,
            "position G(0)",
            "m",
            "Initial shell centre (eq. 61: G(0) = (0.5, 0))",
            ["initial.position_m[0]", "initial.position_m[1]"],
        );
        self.pair_at(
            ui,
            "velocity Ġ(0)",
            "m/s",
            "Initial velocity",
            ["initial.velocity_mps[0]", "initial.velocity_mps[1]"],
        );
        self.pair_at(
            ui,
            "pendulum tilt δ(0)",
            "rad",
            "δx = α − θ, δy = β − φ; 0 hangs down",
            ["initial.tilt_rad[0]", "initial.tilt_rad[1]"],
        );
        self.pair_at(
            ui,
            "tilt rate dδ/dt(0)",
            "rad/s",
            "Initial tilt rates",
            ["initial.tilt_rate_radps[0]", "initial.tilt_rate_radps[1]"],
        );
        self.pair_at(
            ui,
            "estimate error in δ",
            "rad",
            "The observer's initial error in the tilts",
            [
                "initial.estimate_tilt_error_rad[0]",
                "initial.estimate_tilt_error_rad[1]",
            ],
        );
        self.pair_at(
            ui,
            "estimate error Ĝ − G",
            "m",
            "The observer's initial error in the position",
            [
                "initial.estimate_position_error_m[0]",
                "initial.estimate_position_error_m[1]",
            ],
        );
    }

    fn robot_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("plant (section 6)").strong());
        self.num_at(ui, "Ms", "kg", "Shell mass", "plant.shell_mass_kg");
        self.num_at(ui, "Mp", "kg", "Pendulum mass", "plant.pendulum_mass_kg");
        self.num_at(ui, "ρ", "m", "Shell radius", "plant.shell_radius_m");
        self.num_at(
            ui,
            "h",
            "m",
            "Pendulum length (the l of section 6)",
            "plant.pendulum_length_m",
        );
        self.num_at(ui, "g", "m/s²", "Gravity", "plant.gravity_mps2");
        let p = self.draft.plant;
        ui.weak(format!(
            "Is = ⅔ Ms ρ² = {:.5} kg·m², Ip = Mp h²/12 + Mp (h/2)² = {:.5} kg·m² (eq. 12)",
            p.shell_inertia(),
            p.pendulum_inertia()
        ));
        ui.label(RichText::new("nominal model (observer and controller)").strong());
        self.num_at(
            ui,
            "Ms mismatch",
            "%",
            "Nominal shell mass relative to the plant",
            "nominal_mismatch.shell_mass_pct",
        );
        self.num_at(
            ui,
            "Mp mismatch",
            "%",
            "Nominal pendulum mass relative to the plant",
            "nominal_mismatch.pendulum_mass_pct",
        );
        self.num_at(
            ui,
            "ρ mismatch",
            "%",
            "Nominal radius relative to the plant",
            "nominal_mismatch.shell_radius_pct",
        );
        self.num_at(
            ui,
            "h mismatch",
            "%",
            "Nominal pendulum length relative to the plant",
            "nominal_mismatch.pendulum_length_pct",
        );
        let map = self.draft.input_map;
        egui::ComboBox::from_label("input map")
            .selected_text(map.label())
            .show_ui(ui, |ui| {
                for m in InputMap::ALL {
                    if ui
                        .selectable_label(m == map, m.label())
                        .on_hover_text(m.description())
                        .clicked()
                    {
                        self.try_edit("input_map", |d| d.input_map = m);
                    }
                }
            })
            .response
            .on_hover_text(map.description());
        let model = Model::new(p, map);
        let j = model.output_dynamics(&crate::sim::model::State::zeros()).j;
        let tilt_limit = self.draft.max_tilt_rad;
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

    fn controller_ui(&mut self, ui: &mut egui::Ui) {
        let kind = self.draft.controller.kind;
        egui::ComboBox::from_label("control law")
            .selected_text(kind.label())
            .show_ui(ui, |ui| {
                for k in ControllerKind::ALL {
                    if ui.selectable_label(k == kind, k.label()).clicked() {
                        self.try_edit("controller.kind", |d| d.controller.kind = k);
                    }
                }
            });
        match kind {
            ControllerKind::Smc => self.smc_ui(ui),
            ControllerKind::TiltCascade => {
                self.cascade_ui(ui);
                self.num_at(
                    ui,
                    "torque limit",
                    "N·m",
                    "Saturation of each torque (section 6: 10 N·m)",
                    "controller.torque_limit_nm",
                );
                return;
            }
            ControllerKind::FeedbackLinearization => {
                self.pair_at(
                    ui,
                    "K_p",
                    "1/s²",
                    "Position gain (the paper gives none)",
                    ["controller.fl.kp[0]", "controller.fl.kp[1]"],
                );
                self.pair_at(
                    ui,
                    "K_d",
                    "1/s",
                    "Velocity gain (the paper gives none)",
                    ["controller.fl.kd[0]", "controller.fl.kd[1]"],
                );
            }
        }
        self.num_at(
            ui,
            "torque limit",
            "N·m",
            "Saturation of each torque (section 6: 10 N·m)",
            "controller.torque_limit_nm",
        );
        ui.label(RichText::new("safety").strong());
        self.flag(
            ui,
            "J guard",
            "Keep |J_ii| ≥ j_min with its sign at rest, instead of dividing by a J near zero",
            "controller.safety.j_guard",
            |s| &mut s.controller.safety.j_guard,
        );
        self.num_at(
            ui,
            "j_min",
            "m/s²/N·m",
            "J guard threshold (also the 'J near zero' event)",
            "controller.safety.j_min",
        );
        self.flag(
            ui,
            "acceleration clip",
            "Clip the demanded acceleration d²G/dt² per axis",
            "controller.safety.accel_clip",
            |s| &mut s.controller.safety.accel_clip,
        );
        self.num_at(
            ui,
            "max accel.",
            "m/s²",
            "Largest demanded acceleration per axis",
            "controller.safety.accel_max_mps2",
        );
    }

    fn cascade_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new(WHY_CASCADE).small());
        ui.label(RichText::new("outer loop: eq. 52's demand, ζ = I").strong());
        self.surface_gains_ui(ui, "controller.cascade", false);
        let fields = [
            ("ε", "m/s", "Boundary layer of tanh(S/ε)", "boundary_layer"),
            ("λ_δ", "1/s", "Tilt sliding surface slope", "tilt_lambda"),
            ("γ_δ", "1/s", "Tilt reaching gain", "tilt_gamma"),
            ("k_δ", "rad/s²", "Tilt switching gain", "tilt_k"),
            (
                "ε_δ",
                "rad/s",
                "Boundary layer of the tilt switching term",
                "tilt_boundary_layer",
            ),
        ];
        for (i, (label, unit, tip, name)) in fields.into_iter().enumerate() {
            if i == 1 {
                ui.label(
                    RichText::new("inner loop: the tilt, σ = δ̇ − δ̇_d + λ_δ(δ − δ_d)").strong(),
                );
            }
            self.num_at(ui, label, unit, tip, &format!("controller.cascade.{name}"));
        }
        ui.weak(format!(
            "tilt limit δ_max = {:.2} rad (Reference section); no J is inverted, so the J guard and the acceleration clip do not apply",
            self.draft.max_tilt_rad
        ));
    }

    fn smc_ui(&mut self, ui: &mut egui::Ui) {
        self.surface_gains_ui(ui, "controller.smc", true);
        let zeta = self.draft.controller.smc.zeta.choice;
        egui::ComboBox::from_label("ζ")
            .selected_text(zeta.label())
            .show_ui(ui, |ui| {
                for z in ZetaChoice::ALL {
                    if ui.selectable_label(z == zeta, z.label()).clicked() {
                        self.try_edit("controller.smc.zeta.choice", |d| {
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
            self.num_at(
                ui,
                "a",
                "",
                "ζ = [[a, b], [b, c]], positive definite",
                "controller.smc.zeta.custom[0]",
            );
            self.num_at(
                ui,
                "b",
                "",
                "ζ = [[a, b], [b, c]], positive definite",
                "controller.smc.zeta.custom[1]",
            );
            self.num_at(
                ui,
                "c",
                "",
                "ζ = [[a, b], [b, c]], positive definite",
                "controller.smc.zeta.custom[2]",
            );
            self.error_below(ui, "controller.smc.zeta.custom");
        }
        let switching = self.draft.controller.smc.switching;
        ui.horizontal(|ui| {
            ui.label("switching");
            for (sw, label) in [(Switching::Tanh, "tanh(S/ε)"), (Switching::Sign, "sgn(S)")] {
                if ui.selectable_label(sw == switching, label).clicked() {
                    self.try_edit("controller.smc.switching", |d| {
                        d.controller.smc.switching = sw
                    });
                }
            }
        });
        if switching == Switching::Tanh {
            self.num_at(
                ui,
                "ε",
                "m/s",
                "Boundary layer of tanh(S/ε); the paper gives none (1 = plain tanh)",
                "controller.smc.boundary_layer",
            );
        }
    }

    fn observer_ui(&mut self, ui: &mut egui::Ui) {
        let kind = self.draft.observer.kind;
        egui::ComboBox::from_label("observer")
            .selected_text(kind.label())
            .show_ui(ui, |ui| {
                for k in ObserverKind::ALL {
                    if ui.selectable_label(k == kind, k.label()).clicked() {
                        self.try_edit("observer.kind", |d| d.observer.kind = k);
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
            ObserverKind::ModelBased => self.poles_ui(ui),
        }
        if kind != ObserverKind::TrueState {
            self.rbf_ui(ui);
        }
    }

    fn poles_ui(&mut self, ui: &mut egui::Ui) {
        for axis in 0..2 {
            ui.label(
                RichText::new(if axis == 0 {
                    "poles, X subsystem"
                } else {
                    "poles, Y subsystem"
                })
                .strong(),
            );
            let tip =
                "Observer pole of the shell-angle correction (real; slow filters position noise)";
            let name = ["x", "y"][axis];
            let path = format!("observer.poles[{axis}].theta");
            self.num_at(ui, &format!("θ pole {name}"), "1/s", tip, &path);
            for j in 0..3 {
                ui.horizontal(|ui| {
                    self.num_at(
                        ui,
                        &format!("rate pole {} {name}", j + 1),
                        "",
                        "Poles of the observer on the shell rate for (shell rate, δ, dδ/dt)",
                        &format!("observer.poles[{axis}].rate[{j}][0]"),
                    );
                    self.num_at(
                        ui,
                        &format!("im {} {name}", j + 1),
                        "",
                        "Imaginary part; complex poles come as a conjugate pair",
                        &format!("observer.poles[{axis}].rate[{j}][1]"),
                    );
                });
            }
            self.error_below(ui, &format!("observer.poles[{axis}].rate"));
        }
        match observer_gains(&self.draft) {
            Ok(gains) => {
                let lin = Model::new(self.draft.nominal_params(), self.draft.input_map)
                    .linearize_at_rest();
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
                    let color = if stable {
                        ui.visuals().weak_text_color()
                    } else {
                        ui.visuals().error_fg_color
                    };
                    ui.colored_label(
                        color,
                        format!(
                            "   achieved eigenvalues {}{}",
                            text.join(", "),
                            if stable {
                                ""
                            } else {
                                " — NOT all in the left half plane"
                            }
                        ),
                    );
                }
            }
            Err(e) => {
                ui.colored_label(ui.visuals().error_fg_color, e.to_string());
            }
        }
    }

    fn rbf_ui(&mut self, ui: &mut egui::Ui) {
        ui.label(RichText::new("RBF network (eqs. 31–33)").strong());
        self.flag(
            ui,
            "enabled",
            "Learn the residual the nominal model misses",
            "observer.rbf.enabled",
            |s| &mut s.observer.rbf.enabled,
        );
        let mut nodes = self.draft.observer.rbf.nodes as u32;
        ui.horizontal(|ui| {
            ui.label("nodes");
            if ui
                .add(egui::DragValue::new(&mut nodes).speed(0.2))
                .on_hover_text("Gaussian nodes per axis; paper: 18; allowed 1–64")
                .changed()
            {
                self.try_edit("observer.rbf.nodes", |s| {
                    s.observer.rbf.nodes = nodes as usize
                });
            }
        });
        self.error_below(ui, "observer.rbf.nodes");
        self.num_at(
            ui,
            "width η",
            "",
            "Gaussian width in normalized inputs",
            "observer.rbf.width",
        );
        self.num_at(
            ui,
            "learning rate γ",
            "",
            "Adaptation gain of eq. 33",
            "observer.rbf.learning_rate",
        );
        self.num_at(
            ui,
            "σ-modification",
            "",
            "Leakage that keeps the weights bounded (0 = as printed)",
            "observer.rbf.sigma",
        );
        self.flag(
            ui,
            "filter 1/(s + p)",
            "Filter the basis before adapting (eq. 64: p = 2)",
            "observer.rbf.filter",
            |s| &mut s.observer.rbf.filter,
        );
        self.num_at(
            ui,
            "filter pole p",
            "rad/s",
            "eq. 64: 2",
            "observer.rbf.filter_pole_radps",
        );
    }

    fn noise_ui(&mut self, ui: &mut egui::Ui) {
        self.flag(
            ui,
            "measurement noise",
            "Band-limited white noise on the measured θ and φ (section 6)",
            "noise.enabled",
            |s| &mut s.noise.enabled,
        );
        self.num_at(
            ui,
            "power",
            "rad²·s",
            "Noise power; paper: 0.01",
            "noise.power",
        );
        self.num_at(
            ui,
            "sample time",
            "s",
            "Hold time of each sample; paper: 0.1",
            "noise.sample_time_secs",
        );
        self.num_at(
            ui,
            "filter τ",
            "s",
            "Filter 1/(τs + 1); paper: 2",
            "noise.filter_time_constant_secs",
        );
        let mut seed = self.draft.noise.seed;
        ui.horizontal(|ui| {
            ui.label("seed");
            if ui
                .add(egui::DragValue::new(&mut seed).speed(1.0))
                .on_hover_text("Same seed, same run")
                .changed()
            {
                self.try_edit("noise.seed", |s| s.noise.seed = seed);
            }
        });
        ui.weak(format!(
            "filtered standard deviation ≈ {:.4} rad on θ and φ ({:.4} m in position)",
            self.draft.noise.filtered_std(),
            self.draft.noise.filtered_std() * self.draft.plant.shell_radius_m
        ));
    }

    fn export_ui(&mut self, ui: &mut egui::Ui) {
        let base_name = self.preset.clone().unwrap_or_else(|| "scenario".into());
        ui.horizontal_wrapped(|ui| {
            if ui
                .button("Copy link")
                .on_hover_text("A link that opens exactly this scenario")
                .clicked()
            {
                let url = format!(
                    "{}#{}",
                    self.platform.link_base(),
                    link::scenario_fragment(&self.draft, false)
                );
                ui.ctx().copy_text(url);
                self.notify(Level::Info, "Link copied to the clipboard.");
            }
            if ui
                .button("Export CSV")
                .on_hover_text("Every step of the run so far")
                .clicked()
            {
                let mut bytes = Vec::new();
                let result = write_csv(self.sim.records(), &mut bytes)
                    .map_err(|e| e.to_string())
                    .and_then(|()| {
                        self.platform.save_file(
                            &format!("sphere-lab-{base_name}.csv"),
                            "text/csv",
                            &bytes,
                        )
                    });
                self.report(result);
            }
            if ui
                .button("Screenshot PNG")
                .on_hover_text("The whole window as it is now")
                .clicked()
            {
                self.request_screenshot(ui.ctx());
            }
            if self.compare.on
                && ui
                    .button("CSV of all variants")
                    .on_hover_text("Every step of every compared run, led by its variant's letter")
                    .clicked()
            {
                let result = self.variants_csv().and_then(|bytes| {
                    self.platform
                        .save_file("sphere-lab-compare.csv", "text/csv", &bytes)
                });
                self.report(result);
            }
            if ui.button("Save JSON").clicked() {
                let result = self.platform.save_file(
                    &format!("sphere-lab-{base_name}.json"),
                    "application/json",
                    self.draft.to_json().as_bytes(),
                );
                self.report(result);
            }
            if ui
                .button("Open…")
                .on_hover_text("Load a scenario JSON file (or drop one on the window) · O")
                .clicked()
            {
                self.platform.open_file(ui.ctx());
            }
            if ui
                .button("Paste JSON…")
                .on_hover_text("Load a scenario pasted as text")
                .clicked()
            {
                self.json_text = Some(String::new());
            }
        });
        ui.label(RichText::new("metrics").strong());
        self.num_at(
            ui,
            "window from",
            "s",
            "Start of the RMS / max window",
            "metrics.window_start_secs",
        );
        self.num_at(
            ui,
            "window to",
            "s",
            "End of the window",
            "metrics.window_end_secs",
        );
        self.num_at(
            ui,
            "settled below",
            "m",
            "Settling threshold on the path error",
            "metrics.settle_threshold_m",
        );
    }

    pub(super) fn report(&mut self, result: Result<Option<String>, String>) {
        match result {
            Ok(Some(where_)) => self.notify(Level::Info, where_),
            Ok(None) => {}
            Err(e) => self.notify(Level::Error, e),
        }
    }

    /// Status bar: notices, events, why the printed design fails, live metrics.
    pub(super) fn top_ui(&mut self, ui: &mut egui::Ui) {
        egui::Panel::top("status").show(ui, |ui| {
            let mut dismiss = None;
            for (i, n) in self.notices.iter().enumerate() {
                ui.horizontal(|ui| {
                    let color = match n.level {
                        Level::Info => ui.visuals().text_color(),
                        Level::Warning => ui.visuals().warn_fg_color,
                        Level::Error => ui.visuals().error_fg_color,
                    };
                    if ui.small_button("×").clicked() {
                        dismiss = Some(i);
                    }
                    ui.colored_label(color, &n.text);
                });
            }
            if let Some(i) = dismiss {
                self.notices.remove(i);
            }
            self.events_ui(ui);
            self.metrics_ui(ui);
        });
    }

    fn events_ui(&mut self, ui: &mut egui::Ui) {
        let monitor = self.sim.monitor();
        let serious = monitor.events.iter().filter(|e| {
            matches!(
                e.kind,
                EventKind::OverTop { .. }
                    | EventKind::PastHorizontal { .. }
                    | EventKind::JNearZero { .. }
                    | EventKind::Diverged { .. }
            )
        });
        let latest: Vec<String> = serious.clone().rev().take(3).map(|e| e.message()).collect();
        let printed = self.draft.controller.smc.zeta.choice == ZetaChoice::Printed
            || self.draft.observer.kind == ObserverKind::PaperLiteral;
        if latest.is_empty() && !printed {
            let safety = monitor.events.iter().rev().find(|e| {
                matches!(
                    e.kind,
                    EventKind::AccelClip { .. } | EventKind::JGuard { .. }
                )
            });
            if let Some(e) = safety {
                ui.weak(format!("safety: {}", e.message()));
            }
            return;
        }
        ui.horizontal_wrapped(|ui| {
            let total = monitor.events.len() + monitor.dropped;
            ui.colored_label(
                ui.visuals().warn_fg_color,
                format!("{total} events: {}", latest.join(" · ")),
            );
        });
        if printed {
            egui::CollapsingHeader::new(
                RichText::new("This is the paper's design as printed — why it fails")
                    .color(ui.visuals().warn_fg_color),
            )
            .id_salt("why")
            .show(ui, |ui| ui.label(WHY_PRINTED_FAILS));
        }
    }

    fn metrics_ui(&mut self, ui: &mut egui::Ui) {
        let m = self.current_metrics().clone();
        let settle = m
            .settling_time_secs
            .map_or("—".to_string(), |t| format!("{t:.2} s"));
        let sci = |v: f64, unit: &str| {
            if v.is_finite() {
                format!("{v:.3e} {unit}")
            } else {
                format!("— (from {:.1} s)", m.window_secs[0])
            }
        };
        ui.horizontal_wrapped(|ui| {
            let item = |ui: &mut egui::Ui, name: &str, value: String, tip: &str| {
                ui.label(RichText::new(name).weak()).on_hover_text(tip);
                ui.label(RichText::new(value).monospace());
                ui.separator();
            };
            item(
                ui,
                "RMS",
                sci(m.rms_error_m, "m"),
                &format!(
                    "RMS distance to the path over {:.1}–{:.1} s",
                    m.window_secs[0], m.window_secs[1]
                ),
            );
            item(
                ui,
                "max",
                sci(m.max_error_m, "m"),
                "Largest distance to the path over the window",
            );
            if self.sim.governor().is_some() {
                item(
                    ui,
                    "path RMS",
                    sci(m.path_rms_error_m, "m"),
                    "RMS distance to the path curve itself (its nearest point, not the governed \
                     point), over the window",
                );
            }
            item(
                ui,
                "settled",
                settle,
                "Time after which the error stays below the threshold",
            );
            item(
                ui,
                "peak τ",
                format!("{:.3} N·m", m.peak_torque_nm),
                "Largest applied torque",
            );
            item(
                ui,
                "sat.",
                format!("{:.1} %", 100.0 * m.saturation_share),
                "Share of steps with a torque at its limit",
            );
            item(
                ui,
                "∫τ²",
                format!("{:.3}", m.torque_energy),
                "∫(τx² + τy²) dt, N²m²s",
            );
            item(
                ui,
                "δ est. RMS",
                sci(m.tilt_estimate_rms_rad, "rad"),
                "RMS tilt estimation error over the window",
            );
            item(
                ui,
                "over top",
                m.over_top_count.to_string(),
                "Times a pendulum went over the top",
            );
            item(
                ui,
                "max |δ|",
                format!("{:.2} rad", m.max_tilt_rad),
                "Largest pendulum tilt so far",
            );
            if let Some(g) = self.sim.governor() {
                item(
                    ui,
                    "governor",
                    format!(
                        "{:.0} % speed, {:.2} s behind",
                        100.0 * g.rate(),
                        m.progress_lag_secs
                    ),
                    "The speed governor's rate and how far the desired point is behind the clock",
                );
            }
            let f = self.sim.feasibility();
            if f.feasible() {
                // Nothing to say.
            } else if self.sim.governor().is_some() {
                ui.weak("governed: the clock asks too much")
                    .on_hover_text(f.summary());
            } else {
                ui.colored_label(ui.visuals().warn_fg_color, "not feasible on the clock")
                    .on_hover_text(f.summary());
            }
        });
    }

    pub(super) fn help_ui(&mut self, ctx: &egui::Context) {
        let mut open = self.show_help;
        egui::Window::new("Keyboard")
            .open(&mut open)
            .collapsible(false)
            .show(ctx, |ui| {
                egui::Grid::new("keys").show(ui, |ui| {
                    for (key, what) in [
                        ("Space", "play / pause"),
                        (".", "step 1 ms"),
                        (",", "step 100 ms"),
                        ("R", "reset to t = 0"),
                        ("L", "loop on / off"),
                        ("+ / −", "speed × 2 / ÷ 2"),
                        ("O", "open a scenario file (or drop one on the window)"),
                        ("H, ?, F1", "this help"),
                    ] {
                        ui.label(RichText::new(key).monospace());
                        ui.label(what);
                        ui.end_row();
                    }
                });
            });
        self.show_help = open;
    }

    pub(super) fn json_ui(&mut self, ctx: &egui::Context) {
        let Some(mut text) = self.json_text.take() else {
            return;
        };
        let mut open = true;
        let mut load = false;
        egui::Window::new("Load scenario JSON")
            .open(&mut open)
            .show(ctx, |ui| {
                ui.label("Paste a scenario (as saved, or from `sphere-lab preset NAME`):");
                egui::ScrollArea::vertical()
                    .max_height(300.0)
                    .show(ui, |ui| {
                        ui.add(
                            egui::TextEdit::multiline(&mut text)
                                .code_editor()
                                .desired_rows(12)
                                .desired_width(f32::INFINITY),
                        );
                    });
                load = ui.button("Load").clicked();
            });
        if load && self.load_scenario_text("the pasted scenario", &text) {
            return;
        }
        if open {
            self.json_text = Some(text);
        }
    }
}
