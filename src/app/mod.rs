//! The eframe application: panel, plots, diagnostics, persistence, share links. The same code
//! runs natively and in the browser; what differs sits behind [`platform::Platform`].

pub mod clock;
pub mod compare;
pub mod decimate;
mod export;
pub mod jobs;
pub mod link;
mod panel;
pub mod platform;
mod plots;
pub mod tools;
pub mod view3d;
#[cfg(target_arch = "wasm32")]
pub mod web;

use std::sync::{Arc, Mutex};

use web_time::Instant;

use crate::sim::presets::preset;
use crate::sim::{Metrics, Scenario, Simulation};
use clock::Clock;
use link::{LinkRequest, STORAGE_KEY, SavedState};
use platform::Platform;

/// Preset loaded when nothing else is asked for.
pub const DEFAULT_PRESET: &str = "fig4-7-corrected";

/// How the app starts (command line natively, URL fragment on the web).
#[derive(Clone, Debug, Default)]
pub struct AppOptions {
    /// A share-link fragment (`preset=…&play=1` or `scenario=…`); wins over saved state.
    pub link: Option<String>,
    /// Start playing.
    pub play: bool,
    /// Simulate this far before the first frame, s (e.g. a full history for frame timing).
    pub warm_start_secs: f64,
    /// Close after this many frames (native tests).
    pub quit_after_frames: Option<u64>,
    /// Measure CPU time per frame and print it on closing.
    pub frame_timing: bool,
    /// Ignore the saved state.
    pub fresh: bool,
    /// Start the benchmark sweep (20 × 20 runs of 20 s) at once.
    pub start_sweep: Option<BenchmarkSweep>,
}

/// The sweep of the performance figures (see [`SphereLabApp::start_benchmark_sweep`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BenchmarkSweep {
    RbfOff,
    RbfOn,
}

/// How bad a notice is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Notice {
    pub level: Level,
    pub text: String,
}

pub struct SphereLabApp {
    platform: Box<dyn Platform>,
    sim: Simulation,
    clock: Clock,
    /// The scenario as edited in the panel; always valid (rejected edits never land here).
    draft: Scenario,
    preset: Option<String>,
    /// The last rejected edit: field path and the core's message.
    field_error: Option<(String, String)>,
    notices: Vec<Notice>,
    metrics: Metrics,
    metrics_len: usize,
    metrics_at: Option<Instant>,
    looping: bool,
    show_help: bool,
    json_text: Option<String>,
    frames: u64,
    options: AppOptions,
    frame_start: Option<Instant>,
    frame_cpu_ms: Vec<f64>,
    /// Wall time between successive frames, ms (kept when timing frames).
    frame_interval_ms: Vec<f64>,
    plot_data: plots::PlotData,
    /// Counts restarts, so the plot columns and the 3D view know when to start over.
    run: u64,
    /// Runs started so far (every restart of any variant gets a new number).
    runs_started: u64,
    view3d: view3d::View3d,
    compare: compare::Compare,
    tab: Tab,
    tools: tools::Tools,
    /// Where a requested screenshot arrives (filled by eframe after the frame is drawn).
    screenshot: Arc<Mutex<Option<Arc<egui::ColorImage>>>>,
}

/// What the central area shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tab {
    /// 3D view and time plots.
    Live,
    /// e vs ė per axis, S_x vs S_y.
    Phase,
    Sweep,
    Tune,
    MonteCarlo,
}

impl SphereLabApp {
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        platform: Box<dyn Platform>,
        options: AppOptions,
    ) -> Self {
        install_math_font(&cc.egui_ctx);
        let mut notices = Vec::new();
        let mut start: Option<(Scenario, Option<String>)> = None;
        let mut speed = 1.0;
        let mut play = options.play;
        let mut sweep = options.start_sweep;
        if let Some(fragment) = options.link.as_deref() {
            match link::parse_fragment(fragment) {
                Ok(Some(LinkRequest {
                    scenario,
                    preset,
                    play: p,
                    start_sweep,
                })) => {
                    play |= p;
                    sweep = sweep.or(start_sweep);
                    start = Some((scenario, preset));
                }
                Ok(None) => {}
                Err(e) => notices.push(Notice {
                    level: Level::Error,
                    text: format!("Link not loaded: {e}. Defaults loaded."),
                }),
            }
        }
        let saved = cc.storage.and_then(|s| s.get_string(STORAGE_KEY));
        if let Some(text) = saved.filter(|_| start.is_none() && !options.fresh) {
            match SavedState::parse(&text) {
                Ok((scenario, name, saved_speed)) => {
                    speed = saved_speed;
                    start = Some((scenario, name));
                }
                Err(e) => notices.push(Notice {
                    level: Level::Warning,
                    text: format!("Saved state discarded: {e}. Defaults loaded."),
                }),
            }
        }
        let (scenario, preset_name) =
            start.unwrap_or_else(|| (default_scenario(), Some(DEFAULT_PRESET.to_string())));
        let sim = match Simulation::new(scenario.clone()) {
            Ok(sim) => sim,
            Err(e) => {
                notices.push(Notice {
                    level: Level::Error,
                    text: format!("Scenario not loaded: {e}. Defaults loaded."),
                });
                Simulation::new(default_scenario()).unwrap_or_else(|_| unreachable_default())
            }
        };
        let mut app = Self {
            platform,
            draft: sim.scenario().clone(),
            metrics: sim.metrics(),
            metrics_len: 0,
            metrics_at: None,
            sim,
            clock: Clock::new(play, speed),
            preset: preset_name,
            field_error: None,
            notices,
            looping: false,
            show_help: false,
            json_text: None,
            frames: 0,
            options,
            frame_start: None,
            frame_cpu_ms: Vec::new(),
            frame_interval_ms: Vec::new(),
            plot_data: plots::PlotData::default(),
            run: 0,
            runs_started: 0,
            view3d: view3d::View3d::new(cc),
            compare: compare::Compare::default(),
            tab: Tab::Live,
            tools: tools::Tools::default(),
            screenshot: Arc::default(),
        };
        app.warm_start();
        if let Some(which) = sweep {
            app.start_benchmark_sweep(which);
        }
        app
    }

    /// The running simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The 3D view (camera, rect, whether it has a GPU).
    pub fn view3d(&self) -> &view3d::View3d {
        &self.view3d
    }

    /// The scenario as edited in the panel.
    pub fn draft(&self) -> &Scenario {
        &self.draft
    }

    /// The last rejected edit (field path, message).
    pub fn field_error(&self) -> Option<&(String, String)> {
        self.field_error.as_ref()
    }

    pub fn notices(&self) -> &[Notice] {
        &self.notices
    }

    pub fn preset_name(&self) -> Option<&str> {
        self.preset.as_deref()
    }

    pub fn is_playing(&self) -> bool {
        self.clock.playing
    }

    /// Sets the playback speed (clamped to [`clock::SPEED_RANGE`]).
    pub fn set_speed(&mut self, speed: f64) {
        let (lo, hi) = (*clock::SPEED_RANGE.start(), *clock::SPEED_RANGE.end());
        self.clock.speed = if speed.is_finite() {
            speed.clamp(lo, hi)
        } else {
            1.0
        };
    }

    fn warm_start(&mut self) {
        let target = self
            .options
            .warm_start_secs
            .clamp(0.0, self.sim.scenario().duration_secs);
        while self.sim.time() + 0.5 * self.sim.scenario().dt_secs < target {
            if !matches!(self.sim.step(), Ok(true)) {
                break;
            }
        }
    }

    /// Asks for a PNG of the window; it is saved when it arrives (a frame or two later).
    pub fn request_screenshot(&self, ctx: &egui::Context) {
        let slot = Arc::clone(&self.screenshot);
        ctx.request_screenshot(move |image| {
            if let Ok(mut slot) = slot.lock() {
                *slot = Some(image);
            }
        });
    }

    fn save_screenshot(&mut self) {
        let image = self.screenshot.lock().ok().and_then(|mut s| s.take());
        if let Some(image) = image {
            let name = self.preset.clone().unwrap_or_else(|| "scenario".into());
            let result = export::png(&image).and_then(|bytes| {
                self.platform
                    .save_file(&format!("sphere-lab-{name}.png"), "image/png", &bytes)
            });
            self.report(result);
        }
    }

    fn notify(&mut self, level: Level, text: impl Into<String>) {
        self.notices.push(Notice {
            level,
            text: text.into(),
        });
        if self.notices.len() > 8 {
            self.notices.remove(0);
        }
    }

    /// Loads a preset by name and restarts.
    pub fn load_preset(&mut self, name: &str) {
        match preset(name) {
            Ok(scenario) => {
                self.preset = Some(name.to_string());
                self.restart_with(scenario);
            }
            Err(e) => self.notify(Level::Error, e.to_string()),
        }
    }

    /// Loads a scenario from `text` (a file called `name`, or pasted) and restarts; says
    /// whether it loaded, and why not when it did not.
    fn load_scenario_text(&mut self, name: &str, text: &str) -> bool {
        match Scenario::from_json(text) {
            Ok(scenario) => {
                self.preset = None;
                self.restart_with(scenario);
                self.notify(Level::Info, format!("Loaded {name}."));
                true
            }
            Err(e) => {
                self.notify(Level::Error, format!("{name} not loaded: {e}"));
                false
            }
        }
    }

    /// Loads a scenario file chosen in the open dialog or dropped on the window, once read.
    fn poll_opened(&mut self, ctx: &egui::Context) {
        if let Some(file) = ctx.input(|i| i.raw.dropped_files.first().cloned()) {
            self.platform.open_dropped(&file, ctx);
        }
        match self.platform.take_opened() {
            Some(Ok(file)) => {
                self.load_scenario_text(&file.name, &file.text);
            }
            Some(Err(e)) => self.notify(Level::Error, format!("Not loaded: {e}")),
            None => {}
        }
    }

    /// Replaces the scenario and restarts at t = 0 (keeping play/pause).
    fn restart_with(&mut self, scenario: Scenario) {
        match Simulation::new(scenario) {
            Ok(sim) => {
                self.draft = sim.scenario().clone();
                self.sim = sim;
                self.field_error = None;
                self.metrics_len = 0;
                self.runs_started += 1;
                self.run = self.runs_started;
            }
            Err(e) => self.notify(Level::Error, format!("Not applied: {e}")),
        }
    }

    /// Restarts the current scenario (and the compared variants) at t = 0.
    pub fn reset(&mut self) {
        self.restart_with(self.sim.scenario().clone());
        self.reset_variants();
    }

    /// Tries an edit of the draft. A valid result is applied — live when only the controller
    /// or the metrics changed, by restarting otherwise; an invalid one is rejected with the
    /// core's message and changes nothing.
    pub fn try_edit(&mut self, path: &str, edit: impl FnOnce(&mut Scenario)) {
        let mut candidate = self.draft.clone();
        edit(&mut candidate);
        if candidate == self.draft {
            return;
        }
        if let Err(e) = candidate.validate() {
            let field = e.field().unwrap_or(path).to_string();
            self.field_error = Some((field, e.to_string()));
            return;
        }
        self.field_error = None;
        if restarts(self.sim.scenario(), &candidate) {
            self.preset = None;
            self.restart_with(candidate);
        } else {
            let applied = self
                .sim
                .set_controller(candidate.controller)
                .and_then(|()| self.sim.set_metrics(candidate.metrics));
            match applied {
                Ok(()) => {
                    self.draft = candidate;
                    self.metrics_len = 0;
                }
                Err(e) => self.field_error = Some((path.to_string(), e.to_string())),
            }
        }
    }

    /// Advances by `steps` steps; stops at the end (or loops) and on divergence.
    pub fn advance(&mut self, steps: u64) {
        if self.compare.on && !self.compare.others.is_empty() {
            self.advance_variants(steps);
            return;
        }
        for _ in 0..steps {
            match self.sim.step() {
                Ok(true) => {}
                Ok(false) => {
                    if self.looping {
                        self.reset();
                    } else {
                        self.clock.playing = false;
                    }
                    break;
                }
                Err(e) => {
                    self.clock.playing = false;
                    self.report_divergence(&e);
                    break;
                }
            }
        }
    }

    fn report_divergence(&mut self, e: &crate::sim::SimError) {
        if !self.notices.iter().any(|n| n.text.contains("diverged")) {
            self.notify(
                Level::Error,
                format!("{e}. The run is stopped; reset or change the settings."),
            );
        }
    }

    /// Steps by `secs` of simulated time and pauses.
    pub fn step_by(&mut self, secs: f64) {
        self.clock.playing = false;
        let steps = (secs / self.sim.scenario().dt_secs).round().max(1.0) as u64;
        self.advance(steps);
    }

    /// The metrics of the run, recomputed (an O(history) pass) when the run changed, at most
    /// five times a second while playing.
    fn current_metrics(&mut self) -> &Metrics {
        let changed = self.metrics_len != self.sim.records().len();
        let stale = self
            .metrics_at
            .is_none_or(|at| at.elapsed().as_secs_f64() > 0.2);
        if changed && (stale || !self.clock.playing) {
            self.metrics = self.sim.metrics();
            self.metrics_len = self.sim.records().len();
            self.metrics_at = Some(Instant::now());
        }
        &self.metrics
    }

    fn keyboard(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        use egui::Key;
        let pressed = |key| ctx.input(|i| i.key_pressed(key));
        if pressed(Key::Space) {
            self.clock.playing = !self.clock.playing;
        }
        if pressed(Key::Period) {
            self.step_by(0.001);
        }
        if pressed(Key::Comma) {
            self.step_by(0.1);
        }
        if pressed(Key::R) {
            self.reset();
        }
        if pressed(Key::L) {
            self.looping = !self.looping;
        }
        if pressed(Key::Plus) || pressed(Key::Equals) {
            self.clock.speed = (self.clock.speed * 2.0).min(*clock::SPEED_RANGE.end());
        }
        if pressed(Key::Minus) {
            self.clock.speed = (self.clock.speed / 2.0).max(*clock::SPEED_RANGE.start());
        }
        if pressed(Key::O) {
            self.platform.open_file(ctx);
        }
        if pressed(Key::H) || pressed(Key::Questionmark) || pressed(Key::F1) {
            self.show_help = !self.show_help;
        }
    }

    fn publish_markers(&self) {
        let p = &self.platform;
        p.set_marker("ready", "1");
        p.set_marker("frames", &self.frames.to_string());
        p.set_marker("simTime", &format!("{:.3}", self.sim.time()));
        p.set_marker("preset", self.preset.as_deref().unwrap_or(""));
        p.set_marker("scenario", &self.sim.scenario().name);
        p.set_marker("playing", if self.clock.playing { "1" } else { "0" });
        let error = self.sim.failure().map(ToString::to_string).or_else(|| {
            self.notices
                .iter()
                .rev()
                .find(|n| n.level == Level::Error)
                .map(|n| n.text.clone())
        });
        p.set_marker("error", error.as_deref().unwrap_or(""));
        p.set_marker("job", self.tools.job.as_ref().map_or("", |j| j.kind));
        if let Some(r) = self.tools.last_run {
            let busy = r.steps_per_busy_sec().unwrap_or(f64::NAN);
            let rate = r.steps_per_sec();
            p.set_marker(
                "lastJob",
                &format!("{},{:.3},{rate:.0},{busy:.0}", r.kind, r.wall_secs),
            );
        }
        let r = self.view3d.rect;
        p.set_marker(
            "view3d",
            &format!(
                "{:.0},{:.0},{:.0},{:.0}",
                r.min.x,
                r.min.y,
                r.width(),
                r.height()
            ),
        );
    }

    fn finish_frame(&mut self, ctx: &egui::Context) {
        self.frames += 1;
        if let Some(start) = self.frame_start.filter(|_| self.options.frame_timing) {
            self.frame_cpu_ms.push(start.elapsed().as_secs_f64() * 1e3);
        }
        self.publish_markers();
        if self
            .options
            .quit_after_frames
            .is_some_and(|n| self.frames == n)
        {
            if self.options.frame_timing {
                let speed = self.clock.speed;
                print_timing(
                    &format!("frame CPU time at {speed}×"),
                    &mut self.frame_cpu_ms,
                );
                print_timing("frame interval (wall)", &mut self.frame_interval_ms);
                print_timing("3D scene build", &mut self.view3d.build_ms);
                if let Some(mut prepare) = self
                    .view3d
                    .render_stats()
                    .and_then(|s| s.prepare_ms.lock().ok())
                {
                    print_timing("3D upload and encoding", &mut prepare);
                }
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        // Keep drawing while playing, and until a frame budget is used up even when paused.
        if self.clock.playing
            || self
                .options
                .quit_after_frames
                .is_some_and(|n| self.frames < n)
        {
            ctx.request_repaint();
        }
    }
}

/// Whether going from `running` to `candidate` needs a restart (anything but the controller
/// and the metrics changed).
fn restarts(running: &Scenario, candidate: &Scenario) -> bool {
    let mut same = candidate.clone();
    same.controller = running.controller;
    same.metrics = running.metrics;
    same.name.clone_from(&running.name);
    same.description.clone_from(&running.description);
    &same != running
}

/// The equations need glyphs egui's default fonts lack (ᵀ, ⁻¹, subscripts, combining
/// accents, ∫, ≈): a subset of DejaVu Sans is the fallback of both families.
fn install_math_font(ctx: &egui::Context) {
    use egui::epaint::text::{FontInsert, FontPriority, InsertFontFamily};
    let data =
        egui::FontData::from_static(include_bytes!("../../assets/fonts/DejaVuSans-subset.ttf"));
    let families = [egui::FontFamily::Proportional, egui::FontFamily::Monospace]
        .map(|family| InsertFontFamily {
            family,
            priority: FontPriority::Lowest,
        })
        .to_vec();
    ctx.add_font(FontInsert::new("DejaVuSans-subset", data, families));
}

fn default_scenario() -> Scenario {
    preset(DEFAULT_PRESET).unwrap_or_default()
}

#[cold]
fn unreachable_default() -> Simulation {
    // The built-in presets are validated by the test suite; if even the plain default
    // scenario cannot start, nothing sensible can be shown.
    match Simulation::new(Scenario::default()) {
        Ok(sim) => sim,
        Err(e) => panic!("the default scenario does not start: {e}"),
    }
}

fn print_timing(what: &str, samples: &mut [f64]) {
    if samples.is_empty() {
        return;
    }
    // Skip the first frames (start-up, shader compilation).
    let skip = (samples.len() / 10).min(30);
    let s = &mut samples[skip..];
    s.sort_by(f64::total_cmp);
    let q = |p: f64| s[((s.len() - 1) as f64 * p).round() as usize];
    println!(
        "{what}: median {:.3} ms, p90 {:.3} ms, max {:.3} ms over {} frames",
        q(0.5),
        q(0.9),
        q(1.0),
        s.len()
    );
}

impl SphereLabApp {
    /// The live tabs: 3D view and time plots, or phase portraits, of every compared run.
    fn runs_ui(&mut self, ui: &mut egui::Ui) {
        self.plot_data.sync(self.sim.records(), self.run);
        let others = if self.compare.on {
            &mut self.compare.others[..]
        } else {
            &mut []
        };
        for v in others.iter_mut() {
            v.plot_data.sync(v.sim.records(), v.run);
        }
        let active = self.compare.active_slot;
        let trace = |data, slot| plots::Trace {
            data,
            label: compare::slot_name(slot),
            colour: compare::COLOURS[slot % compare::MAX_VARIANTS],
            primary: slot == active,
        };
        let mut traces = vec![trace(&self.plot_data, active)];
        traces.extend(others.iter().map(|v| trace(&v.plot_data, v.slot)));
        traces.sort_by_key(|t| t.label);
        if self.tab == Tab::Phase {
            plots::phase_ui(ui, &self.sim, &traces);
            return;
        }
        let main = view3d::Shown {
            sim: &self.sim,
            run: self.run,
            slot: active,
        };
        let shown: Vec<view3d::Shown<'_>> = others
            .iter()
            .map(|v| view3d::Shown {
                sim: &v.sim,
                run: v.run,
                slot: v.slot,
            })
            .collect();
        let timing = self.options.frame_timing;
        let view3d = &mut self.view3d;
        plots::plots_ui(ui, &self.sim, &traces, |ui| {
            view3d.view3d_ui(ui, main, &shown, timing);
        });
    }
}

impl eframe::App for SphereLabApp {
    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        let now = Instant::now();
        let interval = self
            .frame_start
            .map_or(0.0, |last| (now - last).as_secs_f64());
        if self.options.frame_timing && self.frame_start.is_some() {
            self.frame_interval_ms.push(interval * 1e3);
        }
        self.frame_start = Some(now);
        self.save_screenshot();
        self.poll_job(ctx, interval);
        self.keyboard(ctx);
        self.poll_opened(ctx);
        let frame_secs = f64::from(ctx.input(|i| i.unstable_dt));
        let steps = self
            .clock
            .steps_for_frame(frame_secs, self.sim.scenario().dt_secs);
        self.advance(steps);
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.top_ui(ui);
        egui::Panel::left("panel")
            .resizable(true)
            .default_size(330.0)
            .min_size(220.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.panel_ui(ui));
            });
        egui::CentralPanel::default().show(ui, |ui| {
            ui.horizontal(|ui| {
                let tabs = [
                    (Tab::Live, "Live"),
                    (Tab::Phase, "Phase portraits"),
                    (Tab::Sweep, "Gain sweep"),
                    (Tab::Tune, "Auto-tune"),
                    (Tab::MonteCarlo, "Monte Carlo"),
                ];
                for (tab, title) in tabs {
                    ui.selectable_value(&mut self.tab, tab, title);
                }
            });
            match self.tab {
                Tab::Live | Tab::Phase => self.runs_ui(ui),
                Tab::Sweep => self.sweep_ui(ui),
                Tab::Tune => self.tune_ui(ui),
                Tab::MonteCarlo => self.montecarlo_ui(ui),
            }
        });
        self.help_ui(ui.ctx());
        self.json_ui(ui.ctx());
        let ctx = ui.ctx().clone();
        self.finish_frame(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        let state = SavedState {
            version: link::SAVED_STATE_VERSION,
            scenario_json: self.draft.to_json(),
            preset: self.preset.clone(),
            speed: self.clock.speed,
        };
        storage.set_string(STORAGE_KEY, state.to_json());
    }
}
