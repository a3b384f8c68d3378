//! The tools tabs: gain sweep (heatmap), auto-tune (cost per iteration, start vs best) and
//! Monte Carlo (histogram). Each form builds a core spec from the scenario being edited;
//! the core validates it and names the field of any mistake. One job runs at a time, in the
//! background ([`super::jobs`]).

use egui::{Color32, Sense, Stroke, Vec2};
use egui_plot::{Bar, BarChart, Legend, Line, Plot, PlotPoint, PlotPoints};

use super::jobs::{Finished, Job, JobReport, JobSpec};
use super::{Level, SphereLabApp};
use crate::sim::batch::montecarlo::{MonteCarloResult, MonteCarloSpec};
use crate::sim::batch::sweep::{Axis, SweepResult, SweepSpec};
use crate::sim::batch::tune::{Bound, CostWeights, TuneResult, TuneSpec};
use crate::sim::batch::{Metric, SPEC_VERSION, param_paths, set};

/// The frame interval sliced work aims to keep (30 frames per second), s.
const TARGET_FRAME_SECS: f64 = 1.0 / 30.0;

/// Share of a slow frame's own time that sliced work may add to it.
const SLOW_FRAME_SHARE: f64 = 0.75;

/// Wall time to give sliced work (the web build) in a frame, s: what is left of the target
/// interval after the rest of the last frame, at least 4 ms. When the rest alone is over
/// the target (30 frames/s cannot be kept anyway), [`SLOW_FRAME_SHARE`] of it: the frame
/// rate drops by about 40 %, not to a crawl, and the job still gets ~43 % of the time.
pub fn slice_budget(last_interval_secs: f64, last_slice_secs: f64) -> f64 {
    let rest = (last_interval_secs - last_slice_secs).max(0.0);
    let budget = if rest < TARGET_FRAME_SECS - 0.004 {
        TARGET_FRAME_SECS - rest
    } else {
        SLOW_FRAME_SHARE * rest
    };
    if budget.is_finite() {
        budget.clamp(0.004, 0.1)
    } else {
        0.004
    }
}

/// The forms and results of the tools.
pub struct Tools {
    pub sweep: SweepSpec,
    pub tune: TuneSpec,
    pub montecarlo: MonteCarloSpec,
    /// Colour the heatmap by log₁₀ of the metric.
    log_scale: bool,
    histogram_bins: usize,
    pub job: Option<Job>,
    /// The last rejected spec: which tool and the core's message.
    pub error: Option<(&'static str, String)>,
    pub sweep_result: Option<SweepResult>,
    pub tune_result: Option<TuneResult>,
    pub montecarlo_result: Option<MonteCarloResult>,
    /// How the last finished job went.
    pub last_run: Option<JobReport>,
    /// Where the heatmap's cells were drawn (for tests).
    pub heatmap_rect: egui::Rect,
    /// Where each histogram bar's middle was drawn, with the run a click on it loads (for
    /// tests).
    pub histogram_bars: Vec<(egui::Pos2, Option<u32>)>,
    /// Wall time of the last slice of sliced work, s.
    last_slice_secs: f64,
}

impl Default for Tools {
    fn default() -> Self {
        let axis = |param: &str, min, max| Axis {
            param: param.into(),
            min,
            max,
            steps: 10,
        };
        Self {
            sweep: SweepSpec {
                version: SPEC_VERSION,
                base: Default::default(),
                x: axis("controller.smc.lambda", 5.0, 80.0),
                y: axis("controller.smc.gamma", 1.0, 60.0),
                metric: Metric::RmsError,
                duration_secs: 20.0,
            },
            tune: TuneSpec {
                version: SPEC_VERSION,
                base: Default::default(),
                params: vec![
                    Bound {
                        param: "controller.smc.lambda".into(),
                        min: 1.0,
                        max: 100.0,
                    },
                    Bound {
                        param: "controller.smc.gamma".into(),
                        min: 0.5,
                        max: 100.0,
                    },
                ],
                cost: CostWeights::default(),
                max_iterations: 60,
                duration_secs: 20.0,
            },
            montecarlo: MonteCarloSpec {
                version: SPEC_VERSION,
                base: Default::default(),
                runs: 100,
                spread_percent: 10.0,
                random_noise_seeds: false,
                seed: 1,
                metric: Metric::RmsError,
                duration_secs: 20.0,
            },
            log_scale: true,
            histogram_bins: 20,
            job: None,
            error: None,
            sweep_result: None,
            tune_result: None,
            montecarlo_result: None,
            last_run: None,
            heatmap_rect: egui::Rect::NOTHING,
            histogram_bars: Vec::new(),
            last_slice_secs: 0.0,
        }
    }
}

/// Every parameter path a job can vary (field paths and axis pairs).
fn param_choices() -> &'static [String] {
    static CHOICES: std::sync::OnceLock<Vec<String>> = std::sync::OnceLock::new();
    CHOICES.get_or_init(|| param_paths().into_iter().map(|(p, _, _)| p).collect())
}

fn param_ui(ui: &mut egui::Ui, id: &str, label: &str, path: &mut String) {
    egui::ComboBox::new(id, label)
        .selected_text(path.as_str())
        .width(230.0)
        .height(400.0)
        .show_ui(ui, |ui| {
            for choice in param_choices() {
                ui.selectable_value(path, choice.clone(), choice);
            }
        });
}

fn metric_ui(ui: &mut egui::Ui, id: &str, metric: &mut Metric) {
    egui::ComboBox::new(id, "metric")
        .selected_text(metric.label())
        .show_ui(ui, |ui| {
            for m in Metric::ALL {
                ui.selectable_value(metric, m, m.label());
            }
        });
}

fn number(ui: &mut egui::Ui, label: &str, value: &mut f64) {
    ui.add(
        egui::DragValue::new(value)
            .speed(0.1)
            .max_decimals(4)
            .prefix(format!("{label} ")),
    );
}

fn count<T: egui::emath::Numeric>(ui: &mut egui::Ui, label: &str, value: &mut T) {
    ui.add(
        egui::DragValue::new(value)
            .speed(0.2)
            .prefix(format!("{label} ")),
    );
}

/// Viridis-like colour for `t` in 0–1 (dark blue → green → yellow).
pub fn colour_scale(t: f64) -> Color32 {
    const STOPS: [[f32; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0) as f32
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f32;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f32;
    let c = |k: usize| STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f;
    Color32::from_rgb(c(0) as u8, c(1) as u8, c(2) as u8)
}

impl SphereLabApp {
    /// The sweep of the performance figures: 20 × 20 runs of 20 s of the scenario being
    /// edited with the RBF off or on, λ (both axes) 5–80 by γ (both axes) 1–60.
    pub fn start_benchmark_sweep(&mut self, which: super::BenchmarkSweep) {
        let s = &mut self.tools.sweep;
        (s.x.steps, s.y.steps, s.duration_secs) = (20, 20, 20.0);
        let mut spec = s.clone();
        spec.base = self.draft.clone();
        spec.base.observer.rbf.enabled = which == super::BenchmarkSweep::RbfOn;
        self.tab = super::Tab::Sweep;
        self.start_job("sweep", JobSpec::Sweep(spec));
    }

    /// Runs the sweep form on the scenario being edited (the "Run sweep" button).
    pub fn run_sweep(&mut self) {
        let mut spec = self.tools.sweep.clone();
        spec.base = self.draft.clone();
        self.start_job("sweep", JobSpec::Sweep(spec));
    }

    /// The tools' forms, results and running job.
    pub fn tools(&self) -> &Tools {
        &self.tools
    }

    pub fn tools_mut(&mut self) -> &mut Tools {
        &mut self.tools
    }

    /// Starts `spec` as the background job (replacing none: one at a time).
    fn start_job(&mut self, tool: &'static str, spec: JobSpec) {
        if self.tools.job.is_some() {
            return;
        }
        match Job::start(spec, self.platform.worker_threads()) {
            Ok(job) => {
                self.tools.error = None;
                self.tools.job = Some(job);
            }
            Err(e) => self.tools.error = Some((tool, e.to_string())),
        }
    }

    /// Advances sliced work and collects a finished job; called once per frame.
    pub(super) fn poll_job(&mut self, ctx: &egui::Context, last_interval_secs: f64) {
        let Some(job) = &mut self.tools.job else {
            return;
        };
        let started = web_time::Instant::now();
        job.advance(slice_budget(last_interval_secs, self.tools.last_slice_secs));
        self.tools.last_slice_secs = started.elapsed().as_secs_f64();
        ctx.request_repaint();
        let Some(result) = job.take_finished() else {
            return;
        };
        let kind = job.kind;
        self.tools.last_run = Some(job.report());
        self.tools.job = None;
        match result {
            Ok(Finished::Sweep(r)) => self.tools.sweep_result = Some(r),
            Ok(Finished::Tune(r)) => self.tools.tune_result = Some(r),
            Ok(Finished::MonteCarlo(r)) => self.tools.montecarlo_result = Some(r),
            Err(e) => self.notify(Level::Error, format!("The {kind} failed: {e}")),
        }
    }

    /// Progress bar, ETA and cancel of the running job (and how the last one went).
    fn job_ui(&mut self, ui: &mut egui::Ui, tool: &'static str) {
        if let Some(job) = &self.tools.job {
            let eta = job.eta_secs().map_or("estimating…".to_string(), |s| {
                format!("about {s:.0} s left")
            });
            let text = format!(
                "{} running: {:.0} % · {eta}",
                job.kind,
                100.0 * job.fraction()
            );
            let mut cancel = false;
            ui.horizontal(|ui| {
                ui.add(
                    egui::ProgressBar::new(job.fraction() as f32)
                        .text(text)
                        .desired_width(360.0),
                );
                cancel = ui.button("Cancel").clicked();
            });
            if cancel {
                if let Some(mut job) = self.tools.job.take() {
                    job.cancel();
                }
                self.notify(Level::Info, "Job cancelled.");
            }
        } else if let Some(r) = self.tools.last_run {
            let busy = r.steps_per_busy_sec().map_or(String::new(), |b| {
                format!(" ({:.2} M steps/s while simulating)", b / 1e6)
            });
            ui.weak(format!(
                "last {}: {:.2} s, {:.2} M steps/s{busy}",
                r.kind,
                r.wall_secs,
                r.steps_per_sec() / 1e6
            ));
        }
        if let Some((which, message)) = &self.tools.error
            && *which == tool
        {
            ui.colored_label(ui.visuals().error_fg_color, message);
        }
    }

    fn save_csv(&mut self, name: &str, csv: &str) {
        let result = self.platform.save_file(name, "text/csv", csv.as_bytes());
        self.report(result);
    }

    /// Loads parameter values into the live simulation (live for gains, restart otherwise).
    fn apply_params(&mut self, values: &[(String, f64)]) {
        let path = values.first().map_or(String::new(), |v| v.0.clone());
        self.try_edit(&path, |s| {
            for (p, v) in values {
                // Values come from a validated job, so each is within its field's range.
                let _ = set(s, p, *v);
            }
        });
        if self.field_error.is_none() {
            let text = values
                .iter()
                .map(|(p, v)| format!("{p} = {v:.4}"))
                .collect::<Vec<_>>();
            self.notify(
                Level::Info,
                format!("Loaded {} into the simulation.", text.join(", ")),
            );
        }
    }

    pub(super) fn sweep_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("A grid of runs of the scenario being edited, two parameters varied; colour is the metric (lower is better). Click a cell to load its gains.");
        let busy = self.tools.job.is_some();
        ui.horizontal_wrapped(|ui| {
            let s = &mut self.tools.sweep;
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
            metric_ui(ui, "sweep-metric", &mut self.tools.sweep.metric);
            number(ui, "duration [s]", &mut self.tools.sweep.duration_secs);
            ui.checkbox(&mut self.tools.log_scale, "log colour");
            if ui
                .add_enabled(!busy, egui::Button::new("Run sweep"))
                .clicked()
            {
                self.run_sweep();
            }
            if let Some(r) = &self.tools.sweep_result
                && ui.button("Export CSV").clicked()
            {
                let csv = r.to_csv();
                self.save_csv("sphere-lab-sweep.csv", &csv);
            }
        });
        self.job_ui(ui, "sweep");
        let Some(result) = &self.tools.sweep_result else {
            return;
        };
        let (clicked, rect) = heatmap_ui(ui, result, self.tools.log_scale);
        self.tools.heatmap_rect = rect;
        if let Some((x, y)) = clicked {
            let values = vec![
                (result.spec.x.param.clone(), x),
                (result.spec.y.param.clone(), y),
            ];
            self.apply_params(&values);
        }
    }

    pub(super) fn tune_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Nelder–Mead search for the lowest cost J = w_e ∫‖e‖² dt + w_τ ∫‖τ‖² dt + p_top · over-tops + p_div (if diverged), starting from the scenario being edited.");
        let busy = self.tools.job.is_some();
        let mut remove = None;
        for (i, bound) in self.tools.tune.params.iter_mut().enumerate() {
            ui.horizontal(|ui| {
                param_ui(
                    ui,
                    &format!("tune-{i}"),
                    &format!("parameter {}", i + 1),
                    &mut bound.param,
                );
                number(ui, "from", &mut bound.min);
                number(ui, "to", &mut bound.max);
                if ui
                    .small_button("×")
                    .on_hover_text("Remove this parameter")
                    .clicked()
                {
                    remove = Some(i);
                }
            });
        }
        if let Some(i) = remove {
            self.tools.tune.params.remove(i);
        }
        ui.horizontal_wrapped(|ui| {
            if ui.button("+ parameter").clicked() {
                self.tools.tune.params.push(Bound {
                    param: "controller.smc.k".into(),
                    min: 0.0,
                    max: 2.0,
                });
            }
            let c = &mut self.tools.tune.cost;
            number(ui, "w_e", &mut c.error_weight);
            number(ui, "w_τ", &mut c.torque_weight);
            number(ui, "p_top", &mut c.over_top_penalty);
            number(ui, "p_div", &mut c.divergence_penalty);
            count(ui, "iterations", &mut self.tools.tune.max_iterations);
            number(ui, "duration [s]", &mut self.tools.tune.duration_secs);
            if ui
                .add_enabled(!busy, egui::Button::new("Run auto-tune"))
                .clicked()
            {
                let mut spec = self.tools.tune.clone();
                spec.base = self.draft.clone();
                self.start_job("tune", JobSpec::Tune(spec));
            }
        });
        self.job_ui(ui, "tune");
        let live = self
            .tools
            .job
            .as_ref()
            .filter(|j| j.kind == "auto-tune")
            .map(Job::history);
        let history = live.or_else(|| self.tools.tune_result.as_ref().map(|r| r.history.clone()));
        if let Some(result) = &self.tools.tune_result {
            let mut apply = false;
            egui::Grid::new("tune-result").striped(true).show(ui, |ui| {
                ui.strong("parameter");
                ui.strong("start");
                ui.strong("best");
                ui.end_row();
                for ((p, a), b) in result
                    .params
                    .iter()
                    .zip(&result.start_params)
                    .zip(&result.best_params)
                {
                    ui.label(p);
                    ui.monospace(format!("{a:.4}"));
                    ui.monospace(format!("{b:.4}"));
                    ui.end_row();
                }
                ui.strong("cost J");
                ui.monospace(format!("{:.5e}", result.start_cost));
                ui.monospace(format!("{:.5e}", result.best_cost));
                ui.end_row();
            });
            ui.horizontal(|ui| {
                ui.weak(format!(
                    "{} runs, {} iterations{}",
                    result.evaluations,
                    result.iterations,
                    if result.finished {
                        ""
                    } else {
                        " (stopped early)"
                    }
                ));
                apply = ui.button("Apply best").clicked();
            });
            if apply {
                let values: Vec<(String, f64)> = result
                    .params
                    .iter()
                    .cloned()
                    .zip(result.best_params.iter().copied())
                    .collect();
                self.apply_params(&values);
            }
        }
        if let Some(history) = history.filter(|h| !h.is_empty()) {
            let points: Vec<[f64; 2]> = history
                .iter()
                .map(|&(i, c)| [f64::from(i), c.max(1e-300).log10()])
                .collect();
            Plot::new("tune-cost")
                .height(ui.available_height().max(120.0))
                .x_axis_label("iteration")
                .y_axis_label("log₁₀ best cost J")
                .legend(Legend::default())
                .show(ui, |plot_ui| {
                    plot_ui.line(
                        Line::new("best cost", PlotPoints::new(points))
                            .color(Color32::from_rgb(70, 130, 230)),
                    );
                });
        }
    }

    pub(super) fn montecarlo_ui(&mut self, ui: &mut egui::Ui) {
        ui.label("Runs of the scenario being edited with the plant's masses, radius and pendulum length each drawn within ±spread of nominal (the controller and observer keep the nominal model). Click a bar to load a run from it.");
        let busy = self.tools.job.is_some();
        ui.horizontal_wrapped(|ui| {
            let m = &mut self.tools.montecarlo;
            count(ui, "runs", &mut m.runs);
            number(ui, "spread [%]", &mut m.spread_percent);
            ui.checkbox(&mut m.random_noise_seeds, "random noise seeds");
            count(ui, "seed", &mut m.seed);
            metric_ui(ui, "mc-metric", &mut m.metric);
            number(ui, "duration [s]", &mut m.duration_secs);
            count(ui, "bins", &mut self.tools.histogram_bins);
            if ui
                .add_enabled(!busy, egui::Button::new("Run Monte Carlo"))
                .clicked()
            {
                let mut spec = self.tools.montecarlo.clone();
                spec.base = self.draft.clone();
                self.start_job("montecarlo", JobSpec::MonteCarlo(spec));
            }
            if let Some(r) = &self.tools.montecarlo_result
                && ui.button("Export CSV").clicked()
            {
                let csv = r.to_csv();
                self.save_csv("sphere-lab-montecarlo.csv", &csv);
            }
        });
        self.job_ui(ui, "montecarlo");
        let Some(result) = &self.tools.montecarlo_result else {
            return;
        };
        ui.label(format!(
            "{} runs: {:.1} % over the top, {:.1} % diverged",
            result.runs.len(),
            100.0 * result.share_over_top(),
            100.0 * result.share_diverged()
        ));
        let bins = result.histogram(self.tools.histogram_bins.clamp(1, 200));
        let mut clicked = None;
        let mut bar_centres = Vec::new();
        let metric = result.spec.metric;
        Plot::new("mc-histogram")
            .height(ui.available_height().max(120.0))
            .x_axis_label(metric.label())
            .y_axis_label("runs")
            .show(ui, |plot_ui| {
                // (centre, drawn width) per bin; a bin of equal values gets a visible width.
                let shape = |b: &crate::sim::batch::montecarlo::Bin| {
                    let width = b.hi - b.lo;
                    let width = if width > 0.0 {
                        width
                    } else {
                        (0.1 * b.lo.abs()).max(1e-3)
                    };
                    (0.5 * (b.lo + b.hi), width)
                };
                let bars: Vec<Bar> = bins
                    .iter()
                    .map(|b| {
                        let (centre, width) = shape(b);
                        Bar::new(centre, f64::from(b.count)).width(0.95 * width)
                    })
                    .collect();
                plot_ui.bar_chart(
                    BarChart::new("runs per bin", bars).color(Color32::from_rgb(70, 130, 230)),
                );
                bar_centres = bins
                    .iter()
                    .map(|b| {
                        let middle = PlotPoint::new(shape(b).0, 0.5 * f64::from(b.count));
                        (plot_ui.screen_from_plot(middle), b.representative_run)
                    })
                    .collect();
                if plot_ui.response().clicked()
                    && let Some(p) = plot_ui.pointer_coordinate()
                {
                    clicked = bins
                        .iter()
                        .find(|b| {
                            let (centre, width) = shape(b);
                            (p.x - centre).abs() <= 0.5 * width
                        })
                        .and_then(|b| b.representative_run);
                }
            });
        self.tools.histogram_bars = bar_centres;
        if let Some(i) = clicked {
            let value = result.runs.get(i as usize).map_or(f64::NAN, |r| r.value);
            match result.scenario_of_run(i) {
                Ok(scenario) => {
                    self.preset = None;
                    self.restart_with(scenario);
                    self.notify(
                        Level::Info,
                        format!(
                            "Loaded Monte Carlo run {i} ({} = {value:.4e}).",
                            metric.name()
                        ),
                    );
                }
                Err(e) => self.notify(Level::Error, e.to_string()),
            }
        }
    }
}

/// The values the heatmap colours by: as they are, or their log₁₀ with values ≤ 0 shown as
/// the smallest positive one (zeros are common, e.g. no over-top anywhere); linear when
/// nothing is positive. Infinities and NaN pass through.
fn colour_values(values: &[f64], log_scale: bool) -> Vec<f64> {
    let smallest = values
        .iter()
        .copied()
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    if !log_scale || !smallest.is_finite() {
        return values.to_vec();
    }
    values
        .iter()
        .map(|&v| match v {
            v if v.is_finite() => v.max(smallest).log10(),
            v => v,
        })
        .collect()
}

/// Draws the sweep as a heatmap with a colour bar; returns the clicked cell's (x, y) and
/// the cells' rect.
fn heatmap_ui(
    ui: &mut egui::Ui,
    result: &SweepResult,
    log_scale: bool,
) -> (Option<(f64, f64)>, egui::Rect) {
    let (nx, ny) = (result.x_values.len(), result.y_values.len());
    if nx == 0 || ny == 0 {
        return (None, egui::Rect::NOTHING);
    }
    let shown = colour_values(&result.values, log_scale);
    let finite = shown.iter().copied().filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let span = if hi > lo { hi - lo } else { 1.0 };
    let size = ui.available_size() - Vec2::new(0.0, 4.0);
    let (rect, response) = ui.allocate_exact_size(size.max(Vec2::splat(60.0)), Sense::click());
    let painter = ui.painter_at(rect);
    let text = ui.visuals().text_color();
    let font = egui::FontId::proportional(11.0);
    // Margins: value labels left and below, the colour bar right.
    let plot = egui::Rect::from_min_max(
        rect.min + Vec2::new(70.0, 20.0),
        rect.max - Vec2::new(90.0, 40.0),
    );
    if plot.width() < 10.0 || plot.height() < 10.0 {
        return (None, plot);
    }
    let cell = Vec2::new(plot.width() / nx as f32, plot.height() / ny as f32);
    let cell_rect = |ix: usize, iy: usize| {
        // y grows upwards.
        let min = egui::pos2(
            plot.min.x + ix as f32 * cell.x,
            plot.max.y - (iy + 1) as f32 * cell.y,
        );
        egui::Rect::from_min_size(min, cell)
    };
    for iy in 0..ny {
        for ix in 0..nx {
            let v = shown[iy * nx + ix];
            // +∞: never settled; NaN: no value (the run stopped before the window).
            let colour = if v.is_finite() {
                colour_scale((v - lo) / span)
            } else if v == f64::INFINITY {
                Color32::from_rgb(150, 40, 40)
            } else {
                Color32::from_gray(110)
            };
            painter.rect_filled(cell_rect(ix, iy).shrink(0.5), 0.0, colour);
            if !v.is_finite() {
                let r = cell_rect(ix, iy).shrink(cell.min_elem() * 0.25);
                painter.line_segment(
                    [r.left_top(), r.right_bottom()],
                    Stroke::new(1.0, Color32::from_gray(40)),
                );
            }
        }
    }
    if let Some((bx, by, _)) = result.best() {
        painter.rect_stroke(
            cell_rect(bx, by),
            0.0,
            Stroke::new(2.0, Color32::WHITE),
            egui::StrokeKind::Inside,
        );
    }
    // Axis values: at most ~8 labels per axis.
    let every = |n: usize| n.div_ceil(8).max(1);
    for ix in (0..nx).step_by(every(nx)) {
        let c = cell_rect(ix, 0);
        painter.text(
            egui::pos2(c.center().x, plot.max.y + 4.0),
            egui::Align2::CENTER_TOP,
            format!("{:.3}", result.x_values[ix]),
            font.clone(),
            text,
        );
    }
    for iy in (0..ny).step_by(every(ny)) {
        let c = cell_rect(0, iy);
        painter.text(
            egui::pos2(plot.min.x - 4.0, c.center().y),
            egui::Align2::RIGHT_CENTER,
            format!("{:.3}", result.y_values[iy]),
            font.clone(),
            text,
        );
    }
    painter.text(
        egui::pos2(plot.center().x, plot.max.y + 20.0),
        egui::Align2::CENTER_TOP,
        &result.spec.x.param,
        font.clone(),
        text,
    );
    painter.text(
        egui::pos2(rect.min.x + 2.0, plot.min.y - 2.0),
        egui::Align2::LEFT_BOTTOM,
        &result.spec.y.param,
        font.clone(),
        text,
    );
    // Colour bar.
    let bar = egui::Rect::from_min_max(
        egui::pos2(plot.max.x + 14.0, plot.min.y),
        egui::pos2(plot.max.x + 30.0, plot.max.y),
    );
    let steps = 64;
    for k in 0..steps {
        let t0 = k as f32 / steps as f32;
        let r = egui::Rect::from_min_max(
            egui::pos2(
                bar.min.x,
                bar.max.y - (t0 + 1.0 / steps as f32) * bar.height(),
            ),
            egui::pos2(bar.max.x, bar.max.y - t0 * bar.height()),
        );
        painter.rect_filled(r, 0.0, colour_scale(f64::from(t0)));
    }
    let label = |v: f64| {
        let v = if log_scale { 10f64.powf(v) } else { v };
        format!("{v:.3e}")
    };
    if lo.is_finite() {
        painter.text(
            bar.right_bottom() + Vec2::new(4.0, 0.0),
            egui::Align2::LEFT_BOTTOM,
            label(lo),
            font.clone(),
            text,
        );
        painter.text(
            bar.right_top() + Vec2::new(4.0, 0.0),
            egui::Align2::LEFT_TOP,
            label(hi),
            font.clone(),
            text,
        );
    }
    painter.text(
        egui::pos2(rect.max.x - 2.0, plot.min.y - 4.0),
        egui::Align2::RIGHT_BOTTOM,
        result.spec.metric.label(),
        font,
        text,
    );

    let hovered = response.hover_pos().filter(|p| plot.contains(*p)).map(|p| {
        let ix = (((p.x - plot.min.x) / cell.x) as usize).min(nx - 1);
        let iy = (((plot.max.y - p.y) / cell.y) as usize).min(ny - 1);
        (ix, iy)
    });
    let Some((ix, iy)) = hovered else {
        return (None, plot);
    };
    let (x, y, v) = (
        result.x_values[ix],
        result.y_values[iy],
        result.value(ix, iy),
    );
    painter.rect_stroke(
        cell_rect(ix, iy),
        0.0,
        Stroke::new(1.5, text),
        egui::StrokeKind::Inside,
    );
    let completed = result.completed.get(iy * nx + ix).copied().unwrap_or(false);
    response.clone().on_hover_text(format!(
        "{} = {x:.4}\n{} = {y:.4}\n{} = {v:.4e}{}\nclick to load these gains",
        result.spec.x.param,
        result.spec.y.param,
        result.spec.metric.name(),
        if completed { "" } else { " (did not complete)" }
    ));
    (response.clicked().then_some((x, y)), plot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_keep_thirty_frames_per_second_where_they_can() {
        // A light frame (5 ms of UI): the job gets the rest of 33 ms.
        assert!((slice_budget(0.033, 0.028) - (TARGET_FRAME_SECS - 0.005)).abs() < 1e-12);
        // A heavy frame (100 ms of UI): three quarters as much again, not the whole frame.
        assert!((slice_budget(0.150, 0.050) - 0.075).abs() < 1e-12);
        for bad in [f64::NAN, f64::INFINITY, -1.0, 0.0] {
            let b = slice_budget(bad, 0.0);
            assert!((0.004..=0.1).contains(&b), "{bad} gives {b}");
        }
        assert!(colour_scale(0.0) != colour_scale(1.0));
        let shown = colour_values(&[0.0, 10.0, 100.0, f64::INFINITY, f64::NAN], true);
        assert_eq!(shown[..3], [1.0, 1.0, 2.0]);
        assert_eq!(shown[3], f64::INFINITY);
        assert!(shown[4].is_nan());
        assert_eq!(colour_values(&[0.0, 0.0], true), [0.0, 0.0]);
        assert_eq!(colour_scale(f64::NAN), colour_scale(0.0));
    }
}
