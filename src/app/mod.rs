//! The eframe application. The same code runs natively and in the browser; what differs sits
//! behind [`platform::Platform`].
//!
//! [`SphereLabApp`] is the shell: it owns the [`session::Session`] (the runs, the draft, the
//! clock), the platform, the notices, the windows and the frame statistics. Each frame it
//! hands the session to the panel sections ([`panel`]), the tools ([`tools`]) and the views
//! ([`views::plots`], [`views::view3d`]); what they need from outside the session comes back as
//! [`Action`]s, which only the shell carries out. The rooms below the shell import one another
//! only downwards, the leaves ([`action`], [`slots`], [`view_ids`]) from everywhere, and none
//! the shell (`tests/architecture.rs`).

pub mod action;
mod announce;
mod commands;
pub mod lesson;
pub mod notices;
mod options;
mod panel;
pub mod platform;
mod screen;
pub mod session;
pub mod share;
pub mod slots;
mod style;
pub mod tools;
pub mod view_ids;
pub mod views;

use crate::sim::batch::BatchSpec;
use crate::sim::presets::preset;
use crate::sim::{Scenario, Simulation};
use action::Action;
use notices::{Level, Notice, Notices};
use options::Start;
pub use options::{AppOptions, DEFAULT_PRESET};
use platform::Platform;
use platform::diagnostics::{FrameStats, Markers};
use screen::Tab;
use session::clock::Clock;
use session::{MAX_VARIANTS, Session};
pub use share::link::BenchmarkSweep;
use share::link::{PREFERENCES_KEY, Preferences, STORAGE_KEY, SavedState};
use view_ids::View;

/// The narrow layout's views: the 3D view above the tracking error.
const NARROW_VIEWS: [View; 2] = [View::View3d, View::Time(view_ids::TimePlot::Error)];

/// Wall time a challenge's check may take of each frame, s.
const CHECK_BUDGET_SECS: f64 = 0.008;

/// The application shell.
pub struct SphereLabApp {
    platform: Box<dyn Platform>,
    session: Session,
    notices: Notices,
    /// The tab, and the narrow layout with its drawer.
    screen: screen::Screen,
    /// The keyboard help and its settings.
    help: views::windows::Help,
    /// The paste box's text, while it is open.
    paste: Option<String>,
    /// The field paths the panel showed in the last frame.
    panel_fields: Vec<String>,
    view3d: views::view3d::View3d,
    /// The plots' columns of each compare slot (each follows its run by number).
    plot_data: [views::plots::PlotData; MAX_VARIANTS],
    tools: tools::Tools,
    stats: FrameStats,
    options: AppOptions,
    /// Embed mode (`None`: the full app).
    embed: Option<share::embed::Embed>,
    /// Screenshots and clips.
    capture: share::clips::Capture,
    /// The lesson open, if one.
    guide: Option<lesson::Guide>,
    /// Lean or full drawing, the adapter ([`platform::lean`]).
    look: platform::lean::Look,
    /// Draw only the floor's label ([`AppOptions::render_floor`]).
    render_floor: bool,
    /// What screen readers are told as it happens.
    narrator: announce::Narrator,
}

impl SphereLabApp {
    /// The app on `platform`, started as `options` say.
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        platform: Box<dyn Platform>,
        options: AppOptions,
    ) -> Self {
        cc.egui_ctx.set_fonts(platform::fonts::definitions());
        style::install(&cc.egui_ctx);
        let saved = cc.storage.and_then(|s| s.get_string(STORAGE_KEY));
        let Start {
            scenario,
            preset,
            speed,
            link,
            mut notices,
        } = Start::new(&options, saved);
        let (rendering, backend) = (
            link.rendering.unwrap_or_default(),
            link.backend.unwrap_or_default(),
        );
        let (look, unmet) = platform::lean::Look::new(cc, rendering, backend);
        if let Some(unmet) = unmet {
            notices.push(Level::Warning, unmet);
        }
        let (sim, preset) = match Simulation::new(scenario) {
            Ok(sim) => (sim, preset),
            Err(e) => {
                notices.push(
                    Level::Error,
                    format!("Scenario not loaded: {e}. Defaults loaded."),
                );
                let sim = Simulation::new(options::default_scenario())
                    .unwrap_or_else(|_| unreachable_default());
                (sim, Some(DEFAULT_PRESET.to_string()))
            }
        };
        let mut session = Session::new(sim, preset, Clock::new(link.play, speed));
        if let Some(challenge) = link.challenge {
            let answer = session.draft().clone();
            if let Err(e) = session.open_challenge(*challenge, Some(answer)) {
                notices.push(Level::Error, format!("Challenge not opened: {e}"));
            }
        }
        warm_start(&mut session, link.view_secs.unwrap_or(0.0));
        let mut view3d = views::view3d::View3d::new(cc, look.lean);
        let preferences = cc
            .storage
            .and_then(|s| s.get_string(PREFERENCES_KEY))
            .filter(|_| !options.fresh)
            .map_or_else(|| Ok(Preferences::default()), |t| Preferences::parse(&t))
            .unwrap_or_else(|e| {
                notices.push(Level::Warning, format!("{e:#}: the defaults are used."));
                Preferences::default()
            });
        let reduced_motion = preferences
            .reduced_motion
            .unwrap_or_else(|| platform.prefers_reduced_motion());
        apply_motion(&cc.egui_ctx, &mut view3d, reduced_motion);
        let guide = link
            .lesson
            .and_then(|(id, step)| open_lesson(id, step, &mut session, &mut view3d, &mut notices));
        let mut tools = tools::Tools::new(platform.worker_threads(), platform.run_pool());
        let mut screen = screen::Screen::default();
        if let Some(which) = link.start_sweep {
            tools.start_benchmark_sweep(session.draft(), which == BenchmarkSweep::RbfOn);
            screen.tab = Tab::Tool(tools::jobs::Tool::Sweep);
        }
        Self {
            platform,
            session,
            notices,
            screen,
            help: views::windows::Help {
                reduced_motion,
                character_keys: preferences.character_keys,
                ..views::windows::Help::default()
            },
            paste: None,
            panel_fields: Vec::new(),
            view3d,
            plot_data: Default::default(),
            tools,
            stats: FrameStats::new(options.frame_timing),
            options,
            embed: link.embed.map(share::embed::Embed::new),
            capture: share::clips::Capture::default(),
            guide,
            look,
            render_floor: link.render_floor,
            narrator: announce::Narrator::default(),
        }
    }

    /// The session: the runs, the draft and the clock.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The session, to drive it.
    pub fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }

    /// The 3D view (camera, rect, whether it has a GPU).
    pub fn view3d(&self) -> &views::view3d::View3d {
        &self.view3d
    }

    /// The paths of the scenario fields (numbers and switches) the panel showed in the last
    /// frame, as named in the core's tables.
    pub fn panel_fields(&self) -> &[String] {
        &self.panel_fields
    }

    /// The notices shown.
    pub fn notices(&self) -> &[Notice] {
        self.notices.list()
    }

    /// The tools' forms, results and running job.
    pub fn tools(&self) -> &tools::Tools {
        &self.tools
    }

    /// The tools, to fill their forms.
    pub fn tools_mut(&mut self) -> &mut tools::Tools {
        &mut self.tools
    }

    /// Runs the sweep form on the draft (the "Run sweep" button).
    pub fn run_sweep(&mut self) {
        self.tools.run_sweep(self.session.draft());
    }

    /// Asks for a PNG of the window; it is saved when it arrives (a frame or two later).
    pub fn request_screenshot(&self, ctx: &egui::Context) {
        self.capture.request_screenshot(ctx);
    }

    /// The clip being recorded, if any.
    pub fn recording(&self) -> Option<&share::clips::Recording> {
        self.capture.recording()
    }

    /// Starts recording `spec` (checked against the history).
    pub fn start_recording(&mut self, spec: share::clips::ClipSpec) -> anyhow::Result<()> {
        self.capture.start(spec, self.session.latest_time())
    }

    /// Before the frame is drawn: saves a finished clip, or says why it stopped.
    fn poll_recording(&mut self, ctx: &egui::Context) {
        match self.capture.poll(ctx, self.view3d.rect, &mut self.session) {
            None => {}
            Some(share::clips::ClipDone::Saved(format, file)) => {
                let name = self.session.preset_name().unwrap_or("scenario");
                let saved = self.platform.save_file(
                    &format!("sphere-lab-{name}-clip.{}", format.extension()),
                    format.mime(),
                    &file,
                );
                self.notices.saved(saved);
            }
            Some(share::clips::ClipDone::Failed(e)) => {
                self.notices.error("The clip stopped: ", &e);
            }
        }
    }

    fn save_screenshot(&mut self) {
        if let Some(image) = self.capture.take_screenshot() {
            let name = self.session.preset_name().unwrap_or("scenario");
            let name = format!("sphere-lab-{name}.png");
            let saved = share::downloads::png(&image)
                .and_then(|bytes| self.platform.save_file(&name, "image/png", &bytes));
            self.notices.saved(saved);
        }
    }

    /// Loads a scenario from `text` (a file called `name`, or pasted) and restarts; says
    /// whether it loaded, and why not when it did not.
    fn load_scenario_text(&mut self, name: &str, text: &str) -> bool {
        let loaded = Scenario::from_json(text).and_then(|s| self.session.load_scenario(s));
        match &loaded {
            Ok(()) => self.notices.push(Level::Info, format!("Loaded {name}.")),
            Err(e) => self
                .notices
                .push(Level::Error, format!("{name} not loaded: {e}")),
        }
        loaded.is_ok()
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
            Some(Err(e)) => self.notices.push(Level::Error, format!("Not loaded: {e}")),
            None => {}
        }
    }

    /// Carries out what the embedding page asks for (load a link, play, pause).
    fn host_commands(&mut self) {
        for command in self.platform.take_host_commands() {
            match command {
                share::embed::HostCommand::Play => self.session.set_playing(true),
                share::embed::HostCommand::Pause => self.session.set_playing(false),
                share::embed::HostCommand::Load(fragment) => self.load_link(&fragment),
                share::embed::HostCommand::Check => {
                    if self.session.attempt().is_none() {
                        self.notices
                            .push(Level::Warning, "Nothing to check: no challenge is open.");
                    } else if let Err(e) = self.session.check_challenge() {
                        self.notices.push(Level::Error, format!("Not checked: {e}"));
                    }
                }
            }
        }
    }

    /// Loads a link fragment as the address would (scenario, play, instant, the embed's
    /// views); a bad one is reported and changes nothing.
    fn load_link(&mut self, fragment: &str) {
        let request = match share::link::parse_fragment(fragment) {
            Ok(Some(request)) => request,
            Ok(None) => return,
            Err(e) => return self.notices.error("Link not loaded: ", &e),
        };
        let options = &request.options;
        if options.backend.is_some()
            || options.rendering.is_some()
            || options.render_floor
            || options.start_sweep.is_some()
        {
            self.notices.push(
                Level::Warning,
                "The link's backend, rendering, floor and sweep parts apply when the page opens with it: here they are ignored.",
            );
        }
        if let Some(views) = options.embed.clone() {
            match &mut self.embed {
                Some(embed) => embed.views = views,
                None => self.embed = Some(share::embed::Embed::new(views)),
            }
        }
        if let Some((id, step)) = options.lesson {
            self.guide = open_lesson(
                id,
                step,
                &mut self.session,
                &mut self.view3d,
                &mut self.notices,
            );
            return;
        }
        self.guide = None;
        let challenge = request.options.challenge;
        if challenge.is_none() {
            self.session.leave_challenge();
        }
        let loaded = match (&request.preset, challenge) {
            (_, Some(challenge)) => self
                .session
                .open_challenge(*challenge, Some(request.scenario)),
            (Some(name), None) => self.session.load_preset(name),
            (None, None) => self.session.load_scenario(request.scenario),
        };
        if let Err(e) = loaded {
            return self
                .notices
                .push(Level::Error, format!("Link not loaded: {e}"));
        }
        warm_start(&mut self.session, request.options.view_secs.unwrap_or(0.0));
        self.session.set_playing(request.options.play);
    }

    /// Carries out what the panel and the tools asked for.
    fn perform(&mut self, ctx: &egui::Context, actions: Vec<Action>) {
        for action in actions {
            match action {
                Action::Notify(level, text) => self.notices.push(level, text),
                Action::Diverged(e) => self.notices.diverged(&e),
                Action::Save { name, mime, bytes } => {
                    let saved = bytes.and_then(|b| self.platform.save_file(&name, mime, &b));
                    self.notices.saved(saved);
                }
                Action::Open => self.platform.open_file(ctx),
                Action::Paste => self.paste = Some(String::new()),
                Action::Screenshot => self.request_screenshot(ctx),
                Action::CopyLink => {
                    let view = self.link_view_secs();
                    let draft = self.session.draft();
                    // In a challenge, the challenge with the answer so far.
                    let fragment = match self.session.attempt() {
                        Some(a) => share::link::challenge_fragment(&a.challenge, Some(draft)),
                        None => share::link::scenario_fragment(draft, false, view),
                    };
                    ctx.copy_text(format!("{}#{fragment}", self.platform.link_base()));
                    self.notices
                        .push(Level::Info, "Link copied to the clipboard.");
                }
                Action::CopyFragment { fragment, what } => {
                    ctx.copy_text(format!("{}#{fragment}", self.platform.link_base()));
                    self.notices
                        .push(Level::Info, format!("{what} copied to the clipboard."));
                }
            }
        }
    }

    /// The keys' commands ([`commands::SHORTCUTS`]); `driving`: the arrow keys steer (drive
    /// mode), not the timeline.
    fn keyboard(&mut self, ctx: &egui::Context, driving: bool) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let focused = ctx.memory(egui::Memory::focused);
        if let Some(id) = focused
            && ctx.input(|i| i.key_pressed(egui::Key::Escape))
        {
            ctx.memory_mut(|m| m.surrender_focus(id));
        }
        let keys = self.help.character_keys;
        let pressed = ctx.input(|i| commands::pressed(i, keys, focused.is_some(), driving));
        let shift = ctx.input(|i| i.modifiers.shift);
        for command in pressed {
            self.command(ctx, command, shift);
        }
    }

    /// Carries out `command` (`shift`: held with shift).
    fn command(&mut self, ctx: &egui::Context, command: commands::Command, shift: bool) {
        use commands::Command;
        let session = &mut self.session;
        // The timeline: a frame of 10 ms (100 ms with shift) back or on.
        let frame = if shift { 0.1 } else { 0.01 };
        let step = |session: &mut Session, notices: &mut Notices, secs| {
            if let Some(e) = session.step_by(secs) {
                notices.diverged(&e);
            }
        };
        match command {
            Command::PlayPause => session.toggle_playing(),
            Command::Faster => session.set_speed(session.speed() * 2.0),
            Command::Slower => session.set_speed(session.speed() / 2.0),
            Command::Loop => session.looping = !session.looping,
            Command::Step1Ms => step(session, &mut self.notices, 0.001),
            Command::Step100Ms => step(session, &mut self.notices, 0.1),
            Command::Reset => session.reset(),
            Command::Back | Command::On => {
                let delta = if command == Command::Back {
                    -frame
                } else {
                    frame
                };
                session.set_playing(false);
                session.seek(session.view_time() + delta);
            }
            Command::Start => {
                session.set_playing(false);
                session.seek(0.0);
            }
            Command::Latest => session.go_live(),
            Command::Open => self.platform.open_file(ctx),
            Command::NextStep if self.guide.is_some() => self.navigate(lesson::Nav::Next),
            Command::PreviousStep if self.guide.is_some() => self.navigate(lesson::Nav::Back),
            Command::NextStep | Command::PreviousStep => {}
            Command::Help => self.help.open = !self.help.open,
        }
    }

    fn finish_frame(&mut self, ctx: &egui::Context) {
        // The frame due was drawn at its instant: capture it.
        self.capture.frame_drawn(ctx);
        self.stats.end(self.session.view_time());
        let sim = self.session.simulation();
        let error = sim
            .failure()
            .map(ToString::to_string)
            .or_else(|| self.notices.latest_error().map(str::to_string));
        let clip_formats = share::video::labels(&share::video::offered());
        Markers {
            frames: self.stats.frames,
            sim_time_secs: sim.time(),
            view_time_secs: self.session.view_time(),
            preset: self.session.preset_name().unwrap_or(""),
            scenario: &sim.scenario().name,
            playing: self.session.is_playing(),
            error: error.as_deref().unwrap_or(""),
            notices: self.notices.texts(),
            job: self.tools.job.as_ref().map_or("", |j| j.tool.label()),
            last_job: self.tools.last_run.map(|r| r.marker()),
            clip_formats: &clip_formats,
            view3d: self.view3d.rect,
            lean: self.look.lean,
            adapter: &self.look.adapter,
            ctx,
            drawer: self.screen.drawer_marker(),
        }
        .publish(self.platform.as_ref());
        self.narrate(ctx);
        let frames = self.stats.frames;
        let budget = self.options.quit_after_frames;
        if budget == Some(frames) {
            // Said before the window closes: the native window test's last screenshot is the
            // one taken before this line.
            eprintln!("closing after {frames} frames");
            if self.options.frame_timing {
                self.stats
                    .print(self.session.speed(), self.session.view_time());
                self.view3d.print_timing();
            }
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        // Keep drawing while playing, and until a frame budget is used up even when paused.
        if self.session.is_playing() || budget.is_some_and(|n| frames < n) {
            ctx.request_repaint();
        }
    }

    /// Tells screen readers what changed in this frame.
    fn narrate(&mut self, ctx: &egui::Context) {
        let session = &self.session;
        let scenario = &session.simulation().scenario().name;
        self.narrator.observe(&announce::Scene {
            playing: session.is_playing(),
            scenario: session
                .preset_name()
                .and_then(crate::sim::presets::title)
                .unwrap_or(scenario),
            lesson: self.guide.as_ref().map(|g| {
                let lesson = g.lesson;
                (lesson.title, g.step, lesson.steps.len(), g.current().title)
            }),
            run: session.active().id(),
            events: session.events(),
            view_secs: session.view_time(),
            notices: &self.notices,
            job: self
                .tools
                .job
                .as_ref()
                .map(|j| (j.tool.title(), j.fraction())),
        });
        if let Some(announcement) = self.narrator.due(ctx.input(|i| i.time)) {
            self.platform.announce(announcement);
        }
    }

    /// Whether the 3D view is among the views shown.
    fn shows_3d(&self) -> bool {
        match &self.embed {
            Some(embed) => embed.views.contains(&View::View3d),
            None => !self.render_floor && self.screen.tab == Tab::Live,
        }
    }

    /// Advances a challenge's check; when it has finished, says the verdict and, in an
    /// embed, posts it to the host page (`sphere-lab:result`, [`share::embed`]).
    fn challenge_check(&mut self, ctx: &egui::Context) {
        let Some(attempt) = self.session.attempt() else {
            return;
        };
        if attempt.progress().is_none() {
            return;
        }
        let title = attempt.challenge.title.clone();
        ctx.request_repaint();
        let Some((answer, verdict)) = self.session.advance_check(CHECK_BUDGET_SECS) else {
            return;
        };
        let level = if verdict.passed {
            Level::Info
        } else {
            Level::Warning
        };
        self.notices
            .push(level, format!("“{title}”: {}", verdict.summary()));
        if self.embed.is_some() {
            let message = share::embed::result_message(&title, answer, verdict);
            self.platform.post_to_host(&message);
        }
    }

    /// Drive mode's stick (the UI tests inject a gamepad here).
    pub fn steering_mut(&mut self) -> &mut views::steering::Steering {
        &mut self.view3d.steering
    }

    /// Whether the app is drawn lean ([`platform::lean`]).
    pub fn is_lean(&self) -> bool {
        self.look.lean
    }

    /// Whether the narrow layout (phones) is on, and its drawer open.
    pub fn narrow_layout(&self) -> (bool, bool) {
        (self.screen.narrow(), self.screen.drawer())
    }

    /// The lesson open, if one.
    pub fn guide(&self) -> Option<&lesson::Guide> {
        self.guide.as_ref()
    }

    /// Carries out a lesson's navigation.
    fn navigate(&mut self, nav: lesson::Nav) {
        let Some(guide) = &self.guide else {
            return;
        };
        let (id, step) = (guide.lesson.id, guide.step);
        let target = match nav {
            lesson::Nav::Back => step.saturating_sub(1),
            lesson::Nav::Next => step + 1,
            lesson::Nav::Replay => step,
            lesson::Nav::End => {
                self.guide = None;
                return;
            }
        };
        let (session, view3d) = (&mut self.session, &mut self.view3d);
        self.guide = open_lesson(id, target, session, view3d, &mut self.notices);
    }

    /// The lesson's card above its step's views; `full` adds the way out of the lesson.
    fn lesson_ui(&mut self, ui: &mut egui::Ui, full: bool) {
        let Some(guide) = &self.guide else {
            return;
        };
        let views = guide.current().views;
        let mut nav = None;
        egui::Panel::top("lesson-card").show(ui, |ui| {
            nav = guide.card_ui(ui, &self.session, full);
        });
        egui::CentralPanel::default().show(ui, |ui| {
            self.runs_ui(ui, views::Layout::Grid(views));
        });
        if let Some(nav) = nav {
            self.navigate(nav);
        }
    }

    /// The live tabs (3D view and time plots, or phase portraits) or the embed's views.
    fn runs_ui(&mut self, ui: &mut egui::Ui, layout: views::Layout<'_>) {
        let timing = self.options.frame_timing;
        let (plots, view3d) = (&mut self.plot_data, &mut self.view3d);
        let stroke = views::runs_ui(ui, &self.session, plots, view3d, layout, timing);
        let on_floor = self.view3d.take_stroke();
        let drawn = stroke.or(on_floor);
        if let Some(said) = drawn.and_then(|s| self.session.draw_path(s.points, s.open)) {
            self.notices.push(Level::Info, said);
        }
        if self.session.simulation().drive().is_some() && self.shows_3d() {
            let rect = self.view3d.rect;
            self.view3d.steering.joystick_ui(ui, rect);
        }
        if self.capture.recording().is_some_and(|c| c.spec().caption) && self.shows_3d() {
            share::clips::caption_ui(ui, self.view3d.rect, &self.session);
        }
        if let Some(push) = self.view3d.take_push()
            && let Err(e) = self.session.push_now(push)
        {
            self.notices.push(Level::Warning, format!("no push: {e}"));
        }
    }

    /// Embed mode: the preset's title and a link to the full app on top, the chosen views,
    /// play/pause/reset and the timeline below.
    fn embed_ui(&mut self, ui: &mut egui::Ui, views: &[View], actions: &mut Vec<Action>) {
        egui::Panel::top("embed-title").show(ui, |ui| {
            ui.horizontal(|ui| {
                let preset_title = self
                    .session
                    .preset_name()
                    .and_then(crate::sim::presets::title)
                    .map_or(self.session.draft().name.clone(), str::to_string);
                let title = match &self.guide {
                    Some(guide) => guide.lesson.title.to_string(),
                    None => preset_title,
                };
                ui.add(egui::Label::new(egui::RichText::new(title).strong()).truncate());
                ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                    let url = format!("{}#{}", self.platform.link_base(), self.full_app_fragment());
                    ui.add(
                        egui::Hyperlink::from_label_and_url("open in Sphere Lab ↗", url)
                            .open_in_new_tab(true),
                    );
                });
            });
        });
        egui::Panel::bottom("embed-timeline").show(ui, |ui| {
            views::timeline::compact_ui(ui, &mut self.session);
        });
        if self.session.attempt().is_some() {
            // A challenge in an embed: the panel, to answer it, beside the views.
            egui::Panel::left("embed-panel")
                .resizable(true)
                .default_size(300.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        let fields = &mut self.panel_fields;
                        panel::panel_ui(ui, &mut self.session, actions, fields);
                    });
                });
        }
        if self.guide.is_some() {
            egui::CentralPanel::default().show(ui, |ui| self.lesson_ui(ui, false));
        } else {
            egui::CentralPanel::default()
                .show(ui, |ui| self.runs_ui(ui, views::Layout::Grid(views)));
        }
    }

    /// Sends the embedding page what it is owed this frame ([`share::embed`]).
    fn tell_host(&mut self, ctx: &egui::Context) {
        let session = &self.session;
        let failure = session.simulation().failure().map(ToString::to_string);
        let size = ctx.content_rect().size();
        let report = share::embed::Report {
            run: session.active().id(),
            preset: session.preset_name(),
            scenario: &session.draft().name,
            size: [size.x, size.y],
            failure: failure.as_deref(),
            notices: &self.notices,
            time: (
                session.view_time(),
                session.latest_time(),
                session.is_playing(),
            ),
        };
        let Some(embed) = &mut self.embed else {
            return;
        };
        for message in embed.host.messages(&report) {
            self.platform.post_to_host(&message);
        }
    }

    /// The instant a link carries: the one shown, when it is not moving.
    fn link_view_secs(&self) -> Option<f64> {
        let session = &self.session;
        let still = !session.is_playing() || !session.is_live();
        (still && session.view_time() > 0.0).then(|| session.view_time())
    }

    /// The fragment that opens what the embed shows in the full app: its preset when the
    /// draft is still that preset, else the whole scenario.
    fn full_app_fragment(&self) -> String {
        if let Some(guide) = &self.guide {
            return guide.fragment();
        }
        let session = &self.session;
        if let Some(attempt) = session.attempt() {
            return share::link::challenge_fragment(&attempt.challenge, Some(session.draft()));
        }
        let view = self.link_view_secs();
        let unchanged = session
            .preset_name()
            .filter(|name| preset(name).is_ok_and(|p| &p == session.draft()));
        match unchanged {
            Some(name) => {
                let t = view.map_or(String::new(), |t| format!("&t={t}"));
                format!("preset={name}{t}")
            }
            None => share::link::scenario_fragment(session.draft(), false, view),
        }
    }

    /// The central area's tabs and the chosen one.
    fn central_ui(&mut self, ui: &mut egui::Ui, actions: &mut Vec<Action>) {
        ui.horizontal_wrapped(|ui| {
            let views = [(Tab::Live, "Live"), (Tab::Phase, "Phase portraits")];
            let tools = tools::jobs::Tool::ALL.map(|tool| (Tab::Tool(tool), tool.title()));
            for (tab, title) in views.into_iter().chain(tools) {
                let button = ui.selectable_value(&mut self.screen.tab, tab, title);
                if tab == Tab::Live {
                    platform::marks::mark(ui.ctx(), "liveTab", button.rect);
                }
            }
            if self.guide.is_none() {
                let mut chosen = None;
                ui.menu_button("▶ Lesson", |ui| {
                    for l in lesson::LESSONS {
                        if ui.button(l.title).clicked() {
                            chosen = Some(l.id);
                        }
                    }
                })
                .response
                .on_hover_text("Guided lessons");
                if let Some(id) = chosen {
                    self.screen.tab = Tab::Live;
                    let (session, view3d) = (&mut self.session, &mut self.view3d);
                    self.guide = open_lesson(id, 0, session, view3d, &mut self.notices);
                }
            }
        });
        let (tools, session) = (&mut self.tools, &mut self.session);
        match self.screen.tab {
            Tab::Live if self.guide.is_some() => self.lesson_ui(ui, true),
            Tab::Live if self.screen.narrow() => {
                self.runs_ui(ui, views::Layout::Grid(&NARROW_VIEWS))
            }
            Tab::Live => {
                let framing = self.capture.recording().map(|c| c.spec().framing);
                let layout = if framing == Some(share::clips::Framing::View3d) {
                    views::Layout::Recording
                } else {
                    views::Layout::Full
                };
                self.runs_ui(ui, layout)
            }
            Tab::Phase => self.runs_ui(ui, views::Layout::Phase),
            Tab::Tool(tool) => tools.ui(tool, ui, session, actions),
        }
    }
}

/// Opens the lesson `id` at `step` (from 0) in `session`, framing `view3d`; what goes wrong
/// is told in `notices`.
fn open_lesson(
    id: &str,
    step: usize,
    session: &mut Session,
    view3d: &mut views::view3d::View3d,
    notices: &mut Notices,
) -> Option<lesson::Guide> {
    let lesson = match lesson::lesson(id) {
        Ok(lesson) => lesson,
        Err(e) => {
            notices.error("Lesson not opened: ", &e);
            return None;
        }
    };
    // A lesson loads its own scenarios, whole.
    session.leave_challenge();
    match lesson::Guide::open(lesson, step, session) {
        Ok((guide, diverged)) => {
            if let Some(e) = diverged {
                notices.diverged(&e);
            }
            let step = guide.current();
            view3d.frame(step.camera(), step.shot == lesson::Shot::Follow);
            Some(guide)
        }
        Err(e) => {
            notices.push(Level::Error, format!("Lesson not opened: {e}"));
            None
        }
    }
}

/// Simulates `session` this far before the first frame, s.
/// With `reduced` motion: no animated transitions, no camera that follows by itself.
fn apply_motion(ctx: &egui::Context, view3d: &mut views::view3d::View3d, reduced: bool) {
    view3d.reduced_motion = reduced;
    let seconds = if reduced {
        0.0
    } else {
        egui::Style::default().animation_time
    };
    ctx.all_styles_mut(|s| s.animation_time = seconds);
}

fn warm_start(session: &mut Session, secs: f64) {
    let target = secs.clamp(0.0, session.simulation().scenario().duration_secs);
    let dt = session.simulation().scenario().dt_secs;
    while session.simulation().time() + 0.5 * dt < target {
        let before = session.simulation().time();
        if session.advance(1).is_some() || session.simulation().time() == before {
            break;
        }
    }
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

impl eframe::App for SphereLabApp {
    fn clear_color(&self, visuals: &egui::Visuals) -> [f32; 4] {
        platform::lean::clear_colour(visuals, self.look.lean)
    }

    fn logic(&mut self, ctx: &egui::Context, _frame: &mut eframe::Frame) {
        if self.stats.frames == 0 && self.look.lean && self.shows_3d() {
            // A software renderer compiles the 3D view's pipelines at their first draw: drawn
            // now, they compile while the first frame is laid out.
            let dark = ctx.global_style().visuals.dark_mode;
            views::warm_up(&self.session, &mut self.view3d, dark);
        }
        let interval = self.stats.begin();
        if let Some(scale) = self.look.scale(interval) {
            // A clip is drawn at full resolution, whatever the machine's speed.
            self.view3d.scale = if self.capture.recording().is_some() {
                1.0
            } else {
                scale
            };
        }
        self.save_screenshot();
        self.poll_recording(ctx);
        let playing = self.session.is_playing();
        if self
            .tools
            .poll_job(ctx, interval, playing, &mut self.notices)
            == Some(tools::jobs::Tool::Sweep)
            && let Some(result) = &self.tools.sweep.result
        {
            // For the browser test, which compares it with the native sweep of the same spec.
            self.platform.set_marker("sweepCsv", &result.to_csv());
            self.platform
                .set_marker("sweepSpec", &result.spec.to_json());
        }
        let steering = &mut self.view3d.steering;
        steering.read_gamepad(self.platform.gamepad_stick());
        let driving = steering.drive(ctx, &mut self.session).unwrap_or_else(|e| {
            self.notices
                .push(Level::Warning, format!("Not steered: {e}"));
            true
        });
        self.keyboard(ctx, driving);
        self.poll_opened(ctx);
        self.host_commands();
        if self.options.scrub {
            // A triangle wave over the history, 1.5 % of it per frame.
            let phase = (self.stats.frames as f64 * 0.015) % 2.0;
            let t = self.session.latest_time() * (1.0 - (phase - 1.0).abs());
            self.session.seek(t);
        }
        self.challenge_check(ctx);
        let frame_secs = f64::from(ctx.input(|i| i.unstable_dt));
        if let Some(e) = self.session.tick(frame_secs) {
            self.notices.diverged(&e);
        }
        self.session.refresh_metrics();
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        if self.render_floor {
            egui::CentralPanel::default().show(ui, |ui| {
                ui.label(format!("eframe + wgpu alone: frame {}", self.stats.frames));
            });
            let ctx = ui.ctx().clone();
            ctx.request_repaint();
            self.finish_frame(&ctx);
            return;
        }
        let mut actions = Vec::new();
        #[cfg(not(target_arch = "wasm32"))]
        announce::live_node(ui, self.narrator.latest());
        if let Some(views) = self.embed.as_ref().map(|e| e.views.clone()) {
            self.embed_ui(ui, &views, &mut actions);
            let ctx = ui.ctx().clone();
            self.perform(&ctx, actions);
            self.tell_host(&ctx);
            self.finish_frame(&ctx);
            return;
        }
        self.screen.fit_width(ui.ctx());
        let challenge = self.session.attempt().map(|a| a.challenge.title.as_str());
        self.screen.follow_challenge(challenge);
        let narrow = self.screen.narrow();
        views::status::status_ui(ui, &mut self.session, &mut self.notices, narrow);
        self.screen.drawer_bar_ui(ui);
        let drawer = self.screen.drawer();
        if !self.screen.narrow() {
            egui::Panel::left("panel")
                .resizable(true)
                .default_size(330.0)
                .min_size(220.0)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        let fields = &mut self.panel_fields;
                        panel::panel_ui(ui, &mut self.session, &mut actions, fields);
                    });
                });
        }
        if matches!(self.screen.tab, Tab::Live | Tab::Phase) && !drawer {
            egui::Panel::bottom("timeline").show(ui, |ui| {
                let clip = &mut self.capture.form;
                views::timeline::timeline_ui(ui, &mut self.session, clip, &mut actions);
                self.capture.ui(ui, self.session.latest_time());
            });
        }
        egui::CentralPanel::default().show(ui, |ui| {
            if drawer {
                // The drawer: the panel over the whole width.
                egui::ScrollArea::vertical().show(ui, |ui| {
                    let fields = &mut self.panel_fields;
                    panel::panel_ui(ui, &mut self.session, &mut actions, fields);
                });
            } else {
                self.central_ui(ui, &mut actions);
            }
        });
        let ctx = ui.ctx().clone();
        views::windows::help_ui(&ctx, &mut self.help);
        views::table_window(&ctx, &self.session, &self.plot_data);
        if self.view3d.reduced_motion != self.help.reduced_motion {
            apply_motion(&ctx, &mut self.view3d, self.help.reduced_motion);
        }
        if let Some(text) = views::windows::paste_ui(&ctx, &mut self.paste)
            && self.load_scenario_text("the pasted scenario", &text)
        {
            self.paste = None;
        }
        self.perform(&ctx, actions);
        self.finish_frame(&ctx);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        let state = SavedState {
            version: share::link::SAVED_STATE_VERSION,
            scenario_json: self.session.draft().to_json(),
            preset: self.session.preset_name().map(str::to_string),
            speed: self.session.speed(),
        };
        storage.set_string(STORAGE_KEY, state.to_json());
        let preferences = Preferences::of(
            self.help.character_keys,
            self.help.reduced_motion,
            self.platform.prefers_reduced_motion(),
        );
        storage.set_string(PREFERENCES_KEY, preferences.to_json());
    }
}
