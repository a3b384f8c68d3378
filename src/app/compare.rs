//! Compare mode: up to four scenario variants on the same clock. The variant being edited
//! lives in the app's own fields (so the panel edits it like any scenario); the others wait
//! here and are swapped in when chosen. In the plots their lines overlay, in 3D each is a
//! ghost robot, and a table puts their metrics side by side.

use egui::{Color32, RichText};
use web_time::Instant;

use super::clock::MAX_STEPS_PER_FRAME;
use super::{Level, SphereLabApp, plots::PlotData};
use crate::sim::presets::{PRESETS, preset};
use crate::sim::{Metrics, Scenario, Simulation};

/// Most variants at once, the edited one included.
pub const MAX_VARIANTS: usize = 4;

/// Each slot's colour: in the plots, the 3D view and the table.
pub const COLOURS: [Color32; MAX_VARIANTS] = [
    Color32::from_rgb(70, 130, 230),
    Color32::from_rgb(225, 80, 70),
    Color32::from_rgb(60, 175, 90),
    Color32::from_rgb(170, 100, 220),
];

/// Named sets of presets a comparison can start from.
pub const SETS: &[(&str, &[&str])] = &[
    (
        "Figs. 10–11 corrected",
        &[
            "fig10-11-obs-corrected",
            "fig10-11-smc-corrected",
            "fig10-11-fl-corrected",
        ],
    ),
    (
        "Figs. 10–11 printed",
        &[
            "fig10-11-obs-printed",
            "fig10-11-smc-printed",
            "fig10-11-fl-printed",
        ],
    ),
    (
        "Printed vs corrected (figs. 4–7)",
        &["fig4-7-printed", "fig4-7-corrected"],
    ),
    (
        "Corrected vs robust on the figure-eight",
        &["corrected-figure-eight", "robust-figure-eight"],
    ),
    (
        "Paper's torque map vs a real motor",
        &["robust-circle", "motor-robust-circle"],
    ),
];

pub fn slot_name(slot: usize) -> &'static str {
    ["A", "B", "C", "D"][slot % MAX_VARIANTS]
}

/// A variant waiting while another is edited.
pub struct Variant {
    pub slot: usize,
    pub sim: Simulation,
    pub draft: Scenario,
    pub preset: Option<String>,
    pub plot_data: PlotData,
    pub run: u64,
    pub metrics: Metrics,
    pub metrics_len: usize,
}

#[derive(Default)]
pub struct Compare {
    pub on: bool,
    /// Slot of the variant in the app's own fields.
    pub active_slot: usize,
    pub others: Vec<Variant>,
    /// When the waiting variants' metrics were last computed.
    metrics_at: Option<Instant>,
}

impl Compare {
    fn free_slot(&self) -> Option<usize> {
        (0..MAX_VARIANTS)
            .find(|s| *s != self.active_slot && self.others.iter().all(|v| v.slot != *s))
    }
}

impl SphereLabApp {
    /// Adds a variant running `scenario` from t = 0; returns its slot.
    pub fn add_variant(
        &mut self,
        scenario: Scenario,
        preset: Option<String>,
    ) -> Result<usize, String> {
        let slot = self
            .compare
            .free_slot()
            .ok_or(format!("at most {MAX_VARIANTS} variants"))?;
        let sim = Simulation::new(scenario).map_err(|e| e.to_string())?;
        self.runs_started += 1;
        self.compare.others.push(Variant {
            slot,
            draft: sim.scenario().clone(),
            metrics: sim.metrics(),
            sim,
            preset,
            plot_data: PlotData::default(),
            run: self.runs_started,
            metrics_len: 0,
        });
        self.compare.on = true;
        Ok(slot)
    }

    /// Replaces all variants by the presets of `names` (the first is edited), all from t = 0.
    pub fn load_set(&mut self, names: &[&str]) {
        self.compare.others.clear();
        self.compare.active_slot = 0;
        let Some((first, rest)) = names.split_first() else {
            return;
        };
        self.load_preset(first);
        for name in rest {
            let added = preset(name)
                .map_err(|e| e.to_string())
                .and_then(|s| self.add_variant(s, Some((*name).to_string())));
            if let Err(e) = added {
                self.notify(Level::Error, format!("{name}: {e}"));
            }
        }
        self.compare.on = true;
        self.reset();
    }

    /// Every variant's slot and simulation, in slot order (just the edited one when not
    /// comparing).
    pub fn variants(&self) -> Vec<(usize, &Simulation)> {
        let mut all = vec![(self.compare.active_slot, &self.sim)];
        if self.compare.on {
            all.extend(self.compare.others.iter().map(|v| (v.slot, &v.sim)));
        }
        all.sort_by_key(|v| v.0);
        all
    }

    /// Makes the variant in `slot` the edited one.
    pub fn edit_variant(&mut self, slot: usize) {
        let Some(i) = self.compare.others.iter().position(|v| v.slot == slot) else {
            return;
        };
        let v = &mut self.compare.others[i];
        std::mem::swap(&mut self.sim, &mut v.sim);
        std::mem::swap(&mut self.draft, &mut v.draft);
        std::mem::swap(&mut self.preset, &mut v.preset);
        std::mem::swap(&mut self.plot_data, &mut v.plot_data);
        std::mem::swap(&mut self.run, &mut v.run);
        std::mem::swap(&mut self.metrics, &mut v.metrics);
        std::mem::swap(&mut self.metrics_len, &mut v.metrics_len);
        v.slot = self.compare.active_slot;
        self.compare.active_slot = slot;
        self.field_error = None;
    }

    /// Advances every variant towards the same clock time, `steps` of the edited one's dt
    /// past the latest of them. One that diverges or ends stops alone; the clock stops (or loops)
    /// when none is left running.
    pub(super) fn advance_variants(&mut self, steps: u64) {
        let latest = self
            .compare
            .others
            .iter()
            .map(|v| v.sim.time())
            .fold(self.sim.time(), f64::max);
        let target = latest + steps as f64 * self.sim.scenario().dt_secs;
        // At most a frame's worth of steps each: a variant with a much finer dt than the
        // edited one falls behind the clock rather than stalling the frame.
        let step_to = |sim: &mut Simulation| -> Result<(), crate::sim::SimError> {
            let dt = sim.scenario().dt_secs;
            let mut taken = 0;
            while taken < MAX_STEPS_PER_FRAME && sim.time() + 0.5 * dt < target && sim.step()? {
                taken += 1;
            }
            Ok(())
        };
        if let Err(e) = step_to(&mut self.sim) {
            self.report_divergence(&e);
        }
        for v in &mut self.compare.others {
            // A variant's divergence shows in the table.
            let _ = step_to(&mut v.sim);
        }
        let running = |sim: &Simulation| !sim.is_done() && sim.failure().is_none();
        if !running(&self.sim) && !self.compare.others.iter().any(|v| running(&v.sim)) {
            if self.looping {
                self.reset();
            } else {
                self.clock.playing = false;
            }
        }
    }

    /// Restarts the waiting variants at t = 0.
    pub(super) fn reset_variants(&mut self) {
        for v in &mut self.compare.others {
            if let Ok(sim) = Simulation::new(v.sim.scenario().clone()) {
                v.sim = sim;
                self.runs_started += 1;
                v.run = self.runs_started;
                v.metrics_len = 0;
            }
        }
    }

    /// The panel's compare section.
    pub(super) fn compare_ui(&mut self, ui: &mut egui::Ui) {
        ui.checkbox(&mut self.compare.on, "run variants side by side")
            .on_hover_text(
                "Up to four scenarios on the same clock; choose one to edit it in the panel",
            );
        ui.horizontal_wrapped(|ui| {
            for (title, names) in SETS {
                if ui.button(*title).clicked() {
                    self.load_set(names);
                }
            }
        });
        if ui
            .add_enabled(
                self.compare.free_slot().is_some(),
                egui::Button::new("+ copy of the edited variant"),
            )
            .clicked()
        {
            let added = self.add_variant(self.draft.clone(), self.preset.clone());
            if let Err(e) = added {
                self.notify(Level::Error, e);
            }
            self.reset();
        }
        if !self.compare.on {
            return;
        }
        let mut slots: Vec<usize> = self.compare.others.iter().map(|v| v.slot).collect();
        slots.push(self.compare.active_slot);
        slots.sort_unstable();
        let (mut edit, mut remove) = (None, None);
        for &slot in &slots {
            ui.horizontal(|ui| {
                let name = slot_name(slot);
                let active = slot == self.compare.active_slot;
                let title = self.variant_title(slot);
                let text = RichText::new(format!("{name}: {title}")).color(COLOURS[slot]);
                if ui
                    .selectable_label(active, text)
                    .on_hover_text("Edit this variant in the panel")
                    .clicked()
                {
                    edit = Some(slot);
                }
                if !active
                    && ui
                        .small_button("×")
                        .on_hover_text(format!("Remove variant {name}"))
                        .clicked()
                {
                    remove = Some(slot);
                }
            });
        }
        if let Some(slot) = edit {
            self.edit_variant(slot);
        }
        if let Some(slot) = remove {
            self.compare.others.retain(|v| v.slot != slot);
        }
        self.compare_table_ui(ui);
    }

    /// Every variant's history as one CSV (see [`super::export::variants_csv`]).
    pub(super) fn variants_csv(&self) -> Result<Vec<u8>, String> {
        let mut runs = vec![(slot_name(self.compare.active_slot), self.sim.records())];
        runs.extend(
            self.compare
                .others
                .iter()
                .map(|v| (slot_name(v.slot), v.sim.records())),
        );
        runs.sort_by_key(|r| r.0);
        super::export::variants_csv(&runs)
    }

    fn variant_title(&self, slot: usize) -> String {
        let (preset, scenario) = if slot == self.compare.active_slot {
            (&self.preset, &self.draft)
        } else if let Some(v) = self.compare.others.iter().find(|v| v.slot == slot) {
            (&v.preset, &v.draft)
        } else {
            return String::new();
        };
        preset
            .as_deref()
            .and_then(|name| PRESETS.iter().find(|p| p.name == name))
            .map_or_else(
                || format!("{} (edited)", scenario.name),
                |p| p.title.to_string(),
            )
    }

    /// Metrics of every variant side by side.
    fn compare_table_ui(&mut self, ui: &mut egui::Ui) {
        // O(history) per variant: at most five times a second while playing, as the main one.
        let stale = self
            .compare
            .metrics_at
            .is_none_or(|at| at.elapsed().as_secs_f64() > 0.2);
        if stale || !self.clock.playing {
            for v in &mut self.compare.others {
                if v.metrics_len != v.sim.records().len() {
                    v.metrics = v.sim.metrics();
                    v.metrics_len = v.sim.records().len();
                }
            }
            self.compare.metrics_at = Some(Instant::now());
        }
        let status = |sim: &Simulation| {
            if sim.failure().is_some() {
                "diverged"
            } else if sim.is_done() {
                "done"
            } else {
                "running"
            }
        };
        let active = (
            self.compare.active_slot,
            self.current_metrics().clone(),
            status(&self.sim),
        );
        let mut columns: Vec<(usize, Metrics, &str)> = self
            .compare
            .others
            .iter()
            .map(|v| (v.slot, v.metrics.clone(), status(&v.sim)))
            .collect();
        columns.push(active);
        columns.sort_by_key(|c| c.0);
        let sci = |v: f64| {
            if v.is_finite() {
                format!("{v:.2e}")
            } else {
                "—".into()
            }
        };
        type Row = (&'static str, fn(&Metrics) -> f64);
        let rows: [Row; 6] = [
            ("RMS [m]", |m| m.rms_error_m),
            ("max [m]", |m| m.max_error_m),
            ("peak τ [N·m]", |m| m.peak_torque_nm),
            ("∫τ² dt", |m| m.torque_energy),
            ("δ est. RMS [rad]", |m| m.tilt_estimate_rms_rad),
            ("max |δ| [rad]", |m| m.max_tilt_rad),
        ];
        egui::Grid::new("compare-metrics")
            .striped(true)
            .show(ui, |ui| {
                ui.label("");
                for (slot, _, _) in &columns {
                    ui.label(
                        RichText::new(slot_name(*slot))
                            .color(COLOURS[*slot])
                            .strong(),
                    );
                }
                ui.end_row();
                for (name, get) in rows {
                    ui.label(name);
                    for (_, m, _) in &columns {
                        ui.monospace(sci(get(m)));
                    }
                    ui.end_row();
                }
                ui.label("settled [s]");
                for (_, m, _) in &columns {
                    ui.monospace(
                        m.settling_time_secs
                            .map_or("—".into(), |t| format!("{t:.2}")),
                    );
                }
                ui.end_row();
                ui.label("over top");
                for (_, m, _) in &columns {
                    ui.monospace(m.over_top_count.to_string());
                }
                ui.end_row();
                ui.label("status");
                for (_, _, status) in &columns {
                    if *status == "diverged" {
                        ui.colored_label(ui.visuals().error_fg_color, *status);
                    } else {
                        ui.label(*status);
                    }
                }
                ui.end_row();
            });
    }
}
