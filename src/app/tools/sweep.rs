//! The gain sweep tab: a grid of runs over two parameters, drawn as a heatmap.

use super::{Tools, apply_params, count, heatmap, metric_ui, number, param_ui, save_csv};
use crate::app::Action;
use crate::app::platform::marks;
use crate::app::session::Session;
use crate::app::tools::jobs::Tool;

impl Tools {
    /// The sweep form, its job and its heatmap; a click on a cell loads its gains.
    pub fn sweep_ui(
        &mut self,
        ui: &mut egui::Ui,
        session: &mut Session,
        actions: &mut Vec<Action>,
    ) {
        ui.label("A grid of runs of the scenario being edited, two parameters varied; colour is the metric (lower is better, but for the path's progress share), the best cell outlined. The cost metric is auto-tune's, which counts progress: a slow governor cannot win it. A parameter the scenario does not use is refused before the run. Click a cell to load its gains.");
        let busy = self.job.is_some();
        ui.horizontal_wrapped(|ui| {
            let s = &mut self.sweep;
            for (name, axis) in [("x", &mut s.x), ("y", &mut s.y)] {
                ui.group(|ui| {
                    param_ui(ui, &format!("sweep-{name}"), name, &mut axis.param);
                    number(ui, "from", &mut axis.min);
                    number(ui, "to", &mut axis.max);
                    count(ui, "steps", &mut axis.steps);
                });
            }
        });
        ui.horizontal_wrapped(|ui| {
            metric_ui(ui, "sweep-metric", &mut self.sweep.metric);
            number(ui, "duration [s]", &mut self.sweep.duration_secs);
            ui.checkbox(&mut self.log_scale, "log colour");
            if ui
                .add_enabled(!busy, egui::Button::new("Run sweep"))
                .clicked()
            {
                self.run_sweep(session.draft());
            }
            if let Some(r) = &self.sweep_result
                && ui.button("Export CSV").clicked()
            {
                actions.push(save_csv("sphere-lab-sweep.csv", r.to_csv()));
            }
        });
        self.job_ui(ui, Tool::Sweep, actions);
        let Some(result) = &self.sweep_result else {
            return;
        };
        let (clicked, rect) = heatmap::heatmap_ui(ui, result, self.log_scale);
        marks::mark(ui.ctx(), "heatmap", rect);
        if let Some((x, y)) = clicked {
            let values = [
                (result.spec.x.param.clone(), x),
                (result.spec.y.param.clone(), y),
            ];
            apply_params(session, actions, &values);
        }
    }
}
