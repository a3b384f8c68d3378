//! The Monte Carlo tab: runs of randomly perturbed plants, a histogram of the metric; a click
//! on a bar loads a run from it.

use egui::Color32;
use egui_plot::{Bar, BarChart, Plot, PlotPoint};

use super::{ToolTab, count, job_buttons, metric_ui, number};
use crate::app::action::Action;
use crate::app::notices::Level;
use crate::app::platform::marks;
use crate::app::session::Session;
use crate::app::tools::jobs::{Job, JobSpec, Tool};
use crate::app::views::describe;
use crate::sim::batch::montecarlo::{Bin, MonteCarloResult, MonteCarloSpec};

/// The Monte Carlo tab: its form, its last result and the histogram's bins.
pub struct MonteCarloTab {
    /// The form (its `base` is set from the draft when it runs).
    pub spec: MonteCarloSpec,
    /// The last Monte Carlo's result.
    pub result: Option<MonteCarloResult>,
    /// Bins of the histogram.
    bins: usize,
}

impl MonteCarloTab {
    pub(super) fn new(spec: MonteCarloSpec) -> Self {
        Self {
            spec,
            result: None,
            bins: 20,
        }
    }
}

impl ToolTab for MonteCarloTab {
    const TOOL: Tool = Tool::MonteCarlo;
    const ABOUT: &'static str = "Runs of the scenario being edited with the plant's masses, radius and pendulum length each drawn within ±spread of nominal (the controller and observer keep the nominal model). Click a bar to load a run from it.";

    /// The form, and the spread the model says every robot holds the plan for.
    fn form_ui(
        &mut self,
        ui: &mut egui::Ui,
        session: &Session,
        busy: bool,
        actions: &mut Vec<Action>,
    ) -> Option<JobSpec> {
        let mut start = None;
        ui.horizontal_wrapped(|ui| {
            let m = &mut self.spec;
            count(ui, "runs", &mut m.runs);
            number(ui, "spread [%]", &mut m.spread_percent);
            ui.checkbox(&mut m.random_noise_seeds, "random noise seeds");
            count(ui, "seed", &mut m.seed);
            metric_ui(ui, "mc-metric", &mut m.metric);
            number(ui, "duration [s]", &mut m.duration_secs);
            count(ui, "bins", &mut self.bins);
            let export = self
                .result
                .as_ref()
                .map(|r| ("sphere-lab-montecarlo.csv", || r.to_csv()));
            if job_buttons(ui, busy, "Run Monte Carlo", export, actions) {
                let mut spec = self.spec.clone();
                spec.base = session.draft().clone();
                start = Some(JobSpec::MonteCarlo(spec));
            }
        });
        let f = session.simulation().feasibility();
        let color = if self.spec.spread_percent > f.held_spread_percent {
            ui.visuals().warn_fg_color
        } else {
            ui.visuals().text_color()
        };
        ui.colored_label(color, format!("Before the run: {}.", f.spread_summary()));
        start
    }

    /// The shares over the top and diverged, and the histogram.
    fn result_ui(
        &mut self,
        ui: &mut egui::Ui,
        _running: Option<&Job>,
        session: &mut Session,
        actions: &mut Vec<Action>,
    ) {
        let Some(result) = &self.result else {
            return;
        };
        ui.label(format!(
            "{} runs: {:.1} % over the top, {:.1} % diverged",
            result.runs.len(),
            100.0 * result.share_over_top(),
            100.0 * result.share_diverged()
        ));
        let (clicked, bars) = histogram_ui(ui, result, self.bins.clamp(1, 200));
        for (i, middle) in bars.into_iter().enumerate() {
            let rect = egui::Rect::from_center_size(middle, egui::Vec2::ZERO);
            marks::mark(ui.ctx(), &format!("histogramBar{i}"), rect);
        }
        if let Some(i) = clicked {
            let value = result.runs.get(i as usize).map_or(f64::NAN, |r| r.value);
            let loaded = result
                .scenario_of_run(i)
                .and_then(|scenario| session.load_scenario(scenario));
            actions.push(match loaded {
                Ok(()) => Action::Notify(
                    Level::Info,
                    format!(
                        "Loaded Monte Carlo run {i} ({} = {value:.4e}).",
                        result.spec.metric.name()
                    ),
                ),
                Err(e) => Action::Notify(Level::Error, e.to_string()),
            });
        }
    }
}

/// (centre, drawn width) of a bin; a bin of equal values gets a visible width.
fn bar_shape(b: &Bin) -> (f64, f64) {
    let width = b.hi - b.lo;
    let width = if width > 0.0 {
        width
    } else {
        (0.1 * b.lo.abs()).max(1e-3)
    };
    (0.5 * (b.lo + b.hi), width)
}

/// The histogram of the metric in `bins` bins: the run a click loads, and where each bar's
/// middle was drawn.
fn histogram_ui(
    ui: &mut egui::Ui,
    result: &MonteCarloResult,
    bins: usize,
) -> (Option<u32>, Vec<egui::Pos2>) {
    let bins = result.histogram(bins);
    let mut clicked = None;
    let mut bar_centres = Vec::new();
    let shown = Plot::new("mc-histogram")
        .height(ui.available_height().max(120.0))
        .x_axis_label(result.spec.metric.label())
        .y_axis_label("runs")
        .show(ui, |plot_ui| {
            let bars: Vec<Bar> = bins
                .iter()
                .map(|b| {
                    let (centre, width) = bar_shape(b);
                    Bar::new(centre, f64::from(b.count)).width(0.95 * width)
                })
                .collect();
            plot_ui.bar_chart(
                BarChart::new("runs per bin", bars).color(Color32::from_rgb(70, 130, 230)),
            );
            bar_centres = bins
                .iter()
                .map(|b| {
                    let middle = PlotPoint::new(bar_shape(b).0, 0.5 * f64::from(b.count));
                    plot_ui.screen_from_plot(middle)
                })
                .collect();
            if plot_ui.response().clicked()
                && let Some(p) = plot_ui.pointer_coordinate()
            {
                clicked = bins
                    .iter()
                    .find(|b| {
                        let (centre, width) = bar_shape(b);
                        (p.x - centre).abs() <= 0.5 * width
                    })
                    .and_then(|b| b.representative_run);
            }
        });
    describe::image(ui, &shown.response, "Monte Carlo histogram", || {
        describe::histogram(result, &bins)
    });
    (clicked, bar_centres)
}
