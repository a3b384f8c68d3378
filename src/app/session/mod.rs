//! The session: what the app is running — the edited run and, in compare mode, the other
//! variants, all on one clock — and the edits that change it. Panel sections, tools and the
//! status bar borrow it; the app shell owns it beside the platform, the windows and the
//! frame statistics.

pub mod attempt;
pub mod clock;

use web_time::Instant;

use crate::sim::challenge::{Challenge, Verdict};
use crate::sim::control::ControllerConfig;
use crate::sim::presets::{self, preset};
use crate::sim::record::Event;
use crate::sim::scenario::MetricsConfig;
use crate::sim::world::PushConfig;
use crate::sim::{Metrics, Scenario, SimError, Simulation};
use clock::{Clock, MAX_STEPS_PER_FRAME};

/// Around an event, playback slowed down near events runs slow for this long either side,
/// s of simulated time.
pub const SLOW_WINDOW_SECS: f64 = 0.05;

pub use crate::app::slots::MAX_VARIANTS;

/// The speeds playback slows to near events, × real time.
pub const SLOW_SPEED_RANGE: std::ops::RangeInclusive<f64> = 0.01..=1.0;

/// Metrics are recomputed (an O(history) pass) at most this often while playing, s.
const METRICS_INTERVAL_SECS: f64 = 0.2;

/// One simulated run, the scenario the panel edits for it, and its metrics.
pub struct Run {
    /// Its compare slot (A–D): its colour and letter everywhere.
    pub slot: usize,
    sim: Simulation,
    /// The scenario as edited in the panel; always valid (rejected edits never land here).
    draft: Scenario,
    /// The preset it came from, kept through edits (none for a file or a link's scenario).
    origin: Option<String>,
    /// Whether it was edited since it came from `origin`.
    edited: bool,
    /// The last [`Run::description`] of an edited draft, with that draft: the panel asks every
    /// frame, and the diff against the preset is worth doing only when the draft changes.
    described: std::cell::RefCell<Option<(Scenario, String)>>,
    /// Number of the run: every restart gets a new one, so views know when to start over.
    id: u64,
    metrics: Metrics,
    /// Steps the metrics were computed over.
    metrics_len: usize,
    /// The scenario it started with, and the live edits since (at the step count where each
    /// applied): enough to replay its history exactly.
    started_with: Scenario,
    edits: Vec<(usize, ControllerConfig, MetricsConfig)>,
}

impl Run {
    fn new(slot: usize, sim: Simulation, preset: Option<String>, id: u64) -> Self {
        Self {
            origin: preset,
            edited: false,
            described: std::cell::RefCell::default(),
            slot,
            started_with: sim.scenario().clone(),
            edits: Vec::new(),
            draft: sim.scenario().clone(),
            metrics: sim.metrics(),
            metrics_len: sim.records().len(),
            sim,
            id,
        }
    }

    /// The run restarted as `sim` (number `id`), from the same origin.
    fn restarted(&mut self, sim: Simulation, id: u64) -> Self {
        Self {
            edited: self.edited,
            ..Self::new(self.slot, sim, self.origin.take(), id)
        }
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The scenario as edited in the panel.
    pub fn draft(&self) -> &Scenario {
        &self.draft
    }

    /// The preset it came from, if unchanged since.
    pub fn preset(&self) -> Option<&str> {
        self.origin.as_deref().filter(|_| !self.edited)
    }

    /// What the panel says about the scenario: its own description, or, once a preset's
    /// scenario is edited, what was changed from which preset (the preset's description
    /// speaks of the preset's run, not this one).
    pub fn description(&self) -> String {
        let Some(origin) = self.origin.as_deref().filter(|_| self.edited) else {
            return self.draft.description.clone();
        };
        let mut described = self.described.borrow_mut();
        if let Some((draft, text)) = described.as_ref()
            && *draft == self.draft
        {
            return text.clone();
        }
        let text = Self::changes_from(origin, &self.draft);
        *described = Some((self.draft.clone(), text.clone()));
        text
    }

    /// "Changed from “title”: …", the fields of `draft` that differ from preset `origin`.
    fn changes_from(origin: &str, draft: &Scenario) -> String {
        let Ok(from) = preset(origin) else {
            return String::new();
        };
        let title = presets::title(origin).unwrap_or(origin);
        let changes = crate::sim::scenario::changes(&from, draft);
        if changes.is_empty() {
            return format!("The scenario of “{title}”, edited back to it.");
        }
        let listed: Vec<String> = changes
            .iter()
            .map(|c| format!("{} = {} (was {})", c.path, c.now, c.was))
            .collect();
        format!(
            "Changed from “{title}”: {}. What the preset's description says may not hold here.",
            listed.join("; ")
        )
    }

    /// Number of the run (a new one at every restart).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The metrics, as last refreshed ([`Session::refresh_metrics`]).
    pub fn metrics(&self) -> &Metrics {
        &self.metrics
    }

    /// Running, done or diverged.
    pub fn status(&self) -> &'static str {
        if self.sim.failure().is_some() {
            "diverged"
        } else if self.sim.is_done() {
            "done"
        } else {
            "running"
        }
    }

    fn running(&self) -> bool {
        !self.sim.is_done() && self.sim.failure().is_none()
    }

    /// Steps towards `target_secs`, at most a frame's worth: a run with a much finer dt than
    /// the edited one falls behind the clock rather than stalling the frame.
    fn step_to(&mut self, target_secs: f64) -> Result<(), SimError> {
        let dt = self.sim.scenario().dt_secs;
        let mut taken = 0;
        while taken < MAX_STEPS_PER_FRAME
            && self.sim.time() + 0.5 * dt < target_secs
            && self.sim.step()?
        {
            taken += 1;
        }
        Ok(())
    }

    /// The index of the record shown at `t_secs`: the last one at or before it.
    pub fn index_at(&self, t_secs: f64) -> usize {
        let records = self.sim.records();
        records
            .partition_point(|r| r.t_secs <= t_secs + 1e-9)
            .saturating_sub(1)
            .min(records.len().saturating_sub(1))
    }

    /// A new simulation that replays this run's first `steps` steps exactly (the same
    /// scenario, the same live edits at the same steps).
    fn replay(&self, steps: usize) -> Result<Simulation, SimError> {
        let mut sim = Simulation::new(self.started_with.clone())?;
        let mut edits = self.edits.iter().peekable();
        for step in 0..steps {
            while let Some((_, controller, metrics)) = edits.next_if(|e| e.0 == step) {
                sim.set_controller(*controller)?;
                sim.set_metrics(*metrics)?;
            }
            if !sim.step()? {
                break;
            }
        }
        Ok(sim)
    }

    fn refresh_metrics(&mut self) {
        if self.metrics_len != self.sim.records().len() {
            self.metrics = self.sim.metrics();
            self.metrics_len = self.sim.records().len();
        }
    }
}

/// Why a compare variant could not be added.
#[derive(Debug, thiserror::Error)]
pub enum VariantError {
    /// Every slot is taken.
    #[error("at most {MAX_VARIANTS} variants")]
    Full,
    /// The scenario does not start.
    #[error(transparent)]
    Scenario(#[from] SimError),
}

/// What the app runs: the edited run, the compare variants, the clock and the last rejected
/// edit.
pub struct Session {
    active: Run,
    /// The other compare variants (kept when compare mode is off, shown only when on).
    others: Vec<Run>,
    /// Compare mode: the variants run and show beside the edited one.
    pub comparing: bool,
    /// The last rejected edit: field path and the core's message.
    field_error: Option<(String, String)>,
    /// Play, pause and speed.
    clock: Clock,
    /// The challenge being answered: its locked fields stay as it has them.
    attempt: Option<attempt::Attempt>,
    /// Start over at the end instead of pausing.
    pub looping: bool,
    /// Runs started so far (every restart of any run gets a new number).
    runs_started: u64,
    /// When the metrics were last refreshed while playing.
    metrics_at: Option<Instant>,
    /// The instant shown, when it is in the past of the edited run's history, s; `None`
    /// shows the latest (live).
    view_secs: Option<f64>,
    /// Play at [`Session::slow_speed`] within [`SLOW_WINDOW_SECS`] of an event.
    pub slow_near_events: bool,
    /// The speed near events, × real time, within [`SLOW_SPEED_RANGE`].
    slow_speed: f64,
    /// Pause when the view reaches this instant, s (a lesson's stop).
    pause_at: Option<f64>,
    /// Wall time and simulated (or replayed) time of the recent frames played, s: a moving
    /// window of about [`PACE_WINDOW_SECS`].
    pace: [f64; 2],
}

/// Wall time over which the pace is measured, s.
const PACE_WINDOW_SECS: f64 = 2.0;

impl Session {
    /// A session running `sim` (from `preset`, if one), playing or not.
    pub fn new(sim: Simulation, preset: Option<String>, clock: Clock) -> Self {
        Self {
            active: Run::new(0, sim, preset, 0),
            others: Vec::new(),
            comparing: false,
            field_error: None,
            clock,
            attempt: None,
            looping: false,
            runs_started: 0,
            metrics_at: None,
            view_secs: None,
            slow_near_events: false,
            slow_speed: 0.1,
            pause_at: None,
            pace: [0.0; 2],
        }
    }

    /// The edited run.
    pub fn active(&self) -> &Run {
        &self.active
    }

    /// The edited run's simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.active.sim
    }

    /// The scenario as edited in the panel.
    pub fn draft(&self) -> &Scenario {
        &self.active.draft
    }

    /// The preset the edited run came from, if unchanged since.
    pub fn preset_name(&self) -> Option<&str> {
        self.active.preset()
    }

    /// What the panel says about the edited run's scenario ([`Run::description`]).
    pub fn description(&self) -> String {
        self.active.description()
    }

    /// The last rejected edit (field path, message).
    pub fn field_error(&self) -> Option<&(String, String)> {
        self.field_error.as_ref()
    }

    /// Whether the clock runs.
    pub fn is_playing(&self) -> bool {
        self.clock.playing
    }

    /// Starts or stops the clock.
    pub fn set_playing(&mut self, playing: bool) {
        self.clock.playing = playing;
    }

    /// Starts the clock if it is stopped, stops it if it runs.
    pub fn toggle_playing(&mut self) {
        self.clock.playing = !self.clock.playing;
    }

    /// The playback speed, × real time.
    pub fn speed(&self) -> f64 {
        self.clock.speed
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

    /// The speed near events, × real time.
    pub fn slow_speed(&self) -> f64 {
        self.slow_speed
    }

    /// Sets the speed near events (clamped to [`SLOW_SPEED_RANGE`]; not a number leaves it).
    pub fn set_slow_speed(&mut self, speed: f64) {
        if speed.is_finite() {
            self.slow_speed = speed.clamp(*SLOW_SPEED_RANGE.start(), *SLOW_SPEED_RANGE.end());
        }
    }

    /// Every shown run in slot order: the edited one, and the variants when comparing.
    pub fn runs(&self) -> Vec<&Run> {
        let mut all = vec![&self.active];
        if self.comparing {
            all.extend(&self.others);
        }
        all.sort_by_key(|r| r.slot);
        all
    }

    /// Every shown run's slot and simulation, in slot order.
    pub fn variants(&self) -> Vec<(usize, &Simulation)> {
        self.runs().into_iter().map(|r| (r.slot, &r.sim)).collect()
    }

    /// The slots of all variants, shown or not, in order.
    pub fn slots(&self) -> Vec<usize> {
        let mut slots: Vec<usize> = self.others.iter().map(|v| v.slot).collect();
        slots.push(self.active.slot);
        slots.sort_unstable();
        slots
    }

    /// The run in `slot`, if any.
    pub fn run_in(&self, slot: usize) -> Option<&Run> {
        std::iter::once(&self.active)
            .chain(&self.others)
            .find(|r| r.slot == slot)
    }

    fn free_slot(&self) -> Option<usize> {
        (0..MAX_VARIANTS).find(|s| self.run_in(*s).is_none())
    }

    /// Whether another variant fits.
    pub fn can_add_variant(&self) -> bool {
        self.free_slot().is_some()
    }

    fn next_run_id(&mut self) -> u64 {
        self.runs_started += 1;
        self.runs_started
    }

    /// Loads the preset `name` into the edited run and restarts it.
    pub fn load_preset(&mut self, name: &str) -> Result<(), SimError> {
        self.load_derived(preset(name)?, name)?;
        self.active.edited = false;
        Ok(())
    }

    /// Replaces the edited run's scenario (from a file or a link: no preset) and restarts at
    /// t = 0, keeping play/pause.
    pub fn load_scenario(&mut self, scenario: Scenario) -> Result<(), SimError> {
        self.restart_with(scenario)?;
        (self.active.origin, self.active.edited) = (None, false);
        Ok(())
    }

    /// Replaces the edited run's scenario with `scenario`, an edit of preset `name` (a lesson
    /// step's), and restarts at t = 0.
    pub fn load_derived(&mut self, scenario: Scenario, name: &str) -> Result<(), SimError> {
        self.restart_with(scenario)?;
        (self.active.origin, self.active.edited) = (Some(name.to_string()), true);
        Ok(())
    }

    fn restart_with(&mut self, scenario: Scenario) -> Result<(), SimError> {
        let scenario = match &mut self.attempt {
            // A scenario loaded during a challenge brings only its allowed fields.
            Some(attempt) => {
                let answer = attempt.challenge.answer(&scenario)?;
                attempt.clear_verdict();
                answer
            }
            None => scenario,
        };
        let sim = Simulation::new(scenario)?;
        let id = self.next_run_id();
        self.active = self.active.restarted(sim, id);
        self.field_error = None;
        self.view_secs = None;
        self.pause_at = None;
        Ok(())
    }

    /// Opens `challenge`: its scenario, or the allowed fields of `answer` over it (a link that
    /// carries a student's answer), becomes the edited run's.
    pub fn open_challenge(
        &mut self,
        challenge: Challenge,
        answer: Option<Scenario>,
    ) -> Result<(), SimError> {
        let start = match &answer {
            Some(answer) => challenge.answer(answer)?,
            None => challenge.scenario.clone(),
        };
        let previous = self.attempt.replace(attempt::Attempt::new(challenge));
        if let Err(e) = self.load_scenario(start) {
            self.attempt = previous;
            return Err(e);
        }
        Ok(())
    }

    /// Leaves the challenge: every field can be edited again.
    pub fn leave_challenge(&mut self) {
        self.attempt = None;
    }

    /// The challenge being answered.
    pub fn attempt(&self) -> Option<&attempt::Attempt> {
        self.attempt.as_ref()
    }

    /// Starts checking the draft against the challenge.
    pub fn check_challenge(&mut self) -> Result<(), SimError> {
        let draft = &self.active.draft;
        self.attempt
            .as_mut()
            .map_or(Ok(()), |attempt| attempt.check(draft))
    }

    /// Advances a running check for at most `budget_secs`; its answer and verdict when it
    /// has just finished.
    pub fn advance_check(&mut self, budget_secs: f64) -> Option<&(Scenario, Verdict)> {
        self.attempt.as_mut()?.advance(budget_secs)
    }

    /// Restarts every run at t = 0.
    pub fn reset(&mut self) {
        for i in 0..=self.others.len() {
            let id = self.next_run_id();
            let run = if i == 0 {
                &mut self.active
            } else {
                &mut self.others[i - 1]
            };
            // A scenario that ran once starts again.
            if let Ok(sim) = Simulation::new(run.sim.scenario().clone()) {
                *run = run.restarted(sim, id);
            }
        }
        self.field_error = None;
        self.view_secs = None;
        self.pause_at = None;
    }

    /// Makes the drawn `points` the path (`reference.drawn`, the shape "drawn"; `open`: a
    /// stroke followed there and back), validated as any edit is; what to tell the user when
    /// it was taken (a refusal is the field's error).
    pub fn draw_path(&mut self, points: Vec<[f64; 2]>, open: bool) -> Option<String> {
        self.try_edit("reference.drawn", |d| {
            d.reference.shape = crate::sim::reference::PathShape::Drawn;
            d.reference.drawn = points;
        });
        if self.field_error().is_some() {
            return None;
        }
        Some(if open {
            "Drew an open stroke: the robot follows it there and back.".into()
        } else {
            "Drew a loop: the robot follows it round.".into()
        })
    }

    /// Tries an edit of the draft. A valid result is applied — live when only the controller
    /// or the metrics changed, by restarting otherwise; an invalid one is rejected with the
    /// core's message (kept as the field error) and changes nothing.
    pub fn try_edit(&mut self, path: &str, edit: impl FnOnce(&mut Scenario)) {
        let mut candidate = self.active.draft.clone();
        edit(&mut candidate);
        if candidate == self.active.draft {
            return;
        }
        if let Some(attempt) = &mut self.attempt {
            // Only the allowed fields of an edit count.
            match attempt.challenge.answer(&candidate) {
                Ok(merged) if merged == self.active.draft => {
                    let title = &attempt.challenge.title;
                    let message = format!("locked by the challenge “{title}”");
                    self.field_error = Some((path.to_string(), message));
                    return;
                }
                Ok(merged) => candidate = merged,
                Err(e) => {
                    let field = e.field().unwrap_or(path).to_string();
                    self.field_error = Some((field, e.to_string()));
                    return;
                }
            }
            attempt.clear_verdict();
        }
        if let Err(e) = candidate.validate() {
            let field = e.field().unwrap_or(path).to_string();
            self.field_error = Some((field, e.to_string()));
            return;
        }
        self.field_error = None;
        if restarts(self.active.sim.scenario(), &candidate) {
            match self.restart_with(candidate) {
                Ok(()) => self.active.edited = true,
                Err(e) => self.field_error = Some((path.to_string(), e.to_string())),
            }
            return;
        }
        let run = &mut self.active;
        let applied = run
            .sim
            .set_controller(candidate.controller)
            .and_then(|()| run.sim.set_metrics(candidate.metrics));
        match applied {
            Ok(()) => {
                let step = run.sim.records().len().saturating_sub(1);
                run.edits
                    .push((step, candidate.controller, candidate.metrics));
                run.draft = candidate;
                run.edited = true;
                run.metrics_len = usize::MAX;
            }
            Err(e) => self.field_error = Some((path.to_string(), e.to_string())),
        }
    }

    /// Advances by `steps` of the edited run's dt, every shown run to the same time. A run
    /// that ends or diverges stops alone; the clock pauses (or loops) when none is left
    /// running, and at once when the edited run diverges outside compare mode. Returns the
    /// edited run's divergence when it happens now.
    pub fn advance(&mut self, steps: u64) -> Option<SimError> {
        if steps == 0 {
            return None;
        }
        let comparing = self.comparing && !self.others.is_empty();
        let latest = if comparing {
            self.others
                .iter()
                .map(|v| v.sim.time())
                .fold(self.active.sim.time(), f64::max)
        } else {
            self.active.sim.time()
        };
        let target = latest + steps as f64 * self.active.sim.scenario().dt_secs;
        let diverged = self.active.step_to(target).err();
        if comparing {
            for v in &mut self.others {
                // A variant's divergence shows in the compare table.
                let _ = v.step_to(target);
            }
        }
        let shown =
            std::iter::once(&self.active).chain(if comparing { &self.others[..] } else { &[] });
        if diverged.is_some() && !comparing {
            self.clock.playing = false;
        } else if !shown.into_iter().any(Run::running) {
            if self.looping {
                self.reset();
            } else {
                self.clock.playing = false;
            }
        }
        diverged
    }

    /// Steps by `secs` of simulated time and pauses.
    pub fn step_by(&mut self, secs: f64) -> Option<SimError> {
        self.clock.playing = false;
        if let Some(t) = self.view_secs {
            self.seek(t + secs);
            return None;
        }
        let steps = (secs / self.active.sim.scenario().dt_secs).round().max(1.0) as u64;
        self.advance(steps)
    }

    /// Advances the clock by a frame of `frame_secs`: replays the history while the view is
    /// in the past (going live at its end), simulates otherwise; slower near events when
    /// asked. Returns the edited run's divergence when it happens now.
    pub fn tick(&mut self, frame_secs: f64) -> Option<SimError> {
        let before = self.view_time();
        let diverged = self.tick_clock(frame_secs);
        if self.clock.playing && frame_secs.is_finite() && frame_secs > 0.0 {
            if self.pace[0] > PACE_WINDOW_SECS {
                self.pace = self.pace.map(|v| 0.5 * v);
            }
            self.pace[0] += frame_secs;
            self.pace[1] += self.view_time() - before;
        } else {
            self.pace = [0.0; 2];
        }
        diverged
    }

    /// How fast the shown time moved over the recent frames played, × real time; `None`
    /// until a second has been played.
    pub fn pace(&self) -> Option<f64> {
        (self.pace[0] >= 1.0).then(|| self.pace[1] / self.pace[0])
    }

    fn tick_clock(&mut self, frame_secs: f64) -> Option<SimError> {
        let speed = if self.slow_near_events && self.near_event(self.view_time()) {
            self.slow_speed.min(self.clock.speed)
        } else {
            self.clock.speed
        };
        if let Some(t) = self.view_secs {
            let next = t + self.clock.secs_for_frame(frame_secs, speed);
            match self.pause_at {
                Some(stop) if next >= stop => {
                    self.seek(stop);
                    self.clock.playing = false;
                    self.pause_at = None;
                }
                _ => self.seek(next),
            }
            return None;
        }
        let dt = self.active.sim.scenario().dt_secs;
        let steps = self.clock.steps_for_frame_at(frame_secs, dt, speed);
        self.advance(steps)
    }

    /// Simulates the edited run alone until `stop` holds, it ends or it diverges, and shows
    /// its latest instant. Returns the divergence, if it happens.
    pub fn run_until(&mut self, mut stop: impl FnMut(&Simulation) -> bool) -> Option<SimError> {
        self.view_secs = None;
        let sim = &mut self.active.sim;
        while !stop(sim) {
            match sim.step() {
                Ok(true) => {}
                Ok(false) => break,
                Err(e) => return Some(e),
            }
        }
        None
    }

    /// Plays the history from the start at `speed` and pauses at its latest instant.
    pub fn replay_to_latest(&mut self, speed: f64) {
        self.set_speed(speed);
        self.seek(0.0);
        self.clock.playing = !self.is_live();
        self.pause_at = self.clock.playing.then(|| self.latest_time());
    }

    /// The instant shown, s: the view time in the past, or the latest.
    pub fn view_time(&self) -> f64 {
        self.view_secs.unwrap_or_else(|| self.latest_time())
    }

    /// The latest simulated time of the edited run, s.
    pub fn latest_time(&self) -> f64 {
        self.active.sim.time()
    }

    /// Whether the latest instant is shown (the simulation runs on when playing).
    pub fn is_live(&self) -> bool {
        self.view_secs.is_none()
    }

    /// Shows the instant `t_secs` of the history (clamped to it); its end is live.
    pub fn seek(&mut self, t_secs: f64) {
        let latest = self.latest_time();
        let dt = self.active.sim.scenario().dt_secs;
        self.view_secs = if t_secs.is_nan() || t_secs >= latest - 0.5 * dt {
            None
        } else {
            Some(t_secs.max(0.0))
        };
    }

    /// Shows the latest instant.
    pub fn go_live(&mut self) {
        self.view_secs = None;
        self.pause_at = None;
    }

    /// The index of `run`'s record shown now.
    pub fn shown_index(&self, run: &Run) -> usize {
        match self.view_secs {
            Some(t) => run.index_at(t),
            None => run.sim.records().len().saturating_sub(1),
        }
    }

    /// The edited run's events.
    pub fn events(&self) -> &[Event] {
        &self.active.sim.monitor().events
    }

    /// Whether an event of the edited run lies within [`SLOW_WINDOW_SECS`] of `t_secs`.
    fn near_event(&self, t_secs: f64) -> bool {
        let events = self.events();
        let first_after = events.partition_point(|e| e.t_secs < t_secs - SLOW_WINDOW_SECS);
        events
            .get(first_after)
            .is_some_and(|e| e.t_secs <= t_secs + SLOW_WINDOW_SECS)
    }

    /// Continues from the instant shown: every shown run is replayed up to it exactly, the
    /// rest of their histories is dropped, and the edited run goes on with the draft's
    /// controller and metrics. Returns the simulated time dropped, s.
    pub fn branch_here(&mut self) -> Result<f64, SimError> {
        let Some(t) = self.view_secs else {
            return Ok(0.0);
        };
        let dropped = self.latest_time() - t;
        let comparing = self.comparing;
        for i in 0..=self.others.len() {
            if i > 0 && !comparing {
                break;
            }
            let id = self.next_run_id();
            let run = if i == 0 {
                &mut self.active
            } else {
                &mut self.others[i - 1]
            };
            let steps = run.index_at(t);
            let mut sim = run.replay(steps)?;
            let mut edits: Vec<_> = run.edits.iter().filter(|e| e.0 < steps).copied().collect();
            if i == 0 {
                sim.set_controller(run.draft.controller)?;
                sim.set_metrics(run.draft.metrics)?;
                edits.push((steps, run.draft.controller, run.draft.metrics));
            }
            let started_with = run.started_with.clone();
            let draft = run.draft.clone();
            *run = run.restarted(sim, id);
            run.started_with = started_with;
            run.edits = edits;
            run.draft = draft;
        }
        self.view_secs = None;
        self.clock.playing = false;
        Ok(dropped)
    }

    /// Pushes the edited run now (its latest simulated instant): the push joins the scenario it
    /// started with, so replay, branching and links give the same run, and the run so far is
    /// replayed with it, exactly as a replay would compute it. Plays or pauses as before.
    pub fn push_now(&mut self, push: PushConfig) -> Result<(), SimError> {
        let id = self.next_run_id();
        let run = &mut self.active;
        let steps = run.sim.records().len().saturating_sub(1);
        let mut started = run.started_with.clone();
        started.world.pushes.push(PushConfig {
            time_secs: run.sim.time(),
            ..push
        });
        started.validate()?;
        let previous = std::mem::replace(&mut run.started_with, started);
        // Edits made at this very step apply after the replayed steps, as they did live.
        let replayed = run.replay(steps).and_then(|mut sim| {
            for (_, controller, metrics) in run.edits.iter().filter(|e| e.0 >= steps) {
                sim.set_controller(*controller)?;
                sim.set_metrics(*metrics)?;
            }
            Ok(sim)
        });
        match replayed {
            Ok(sim) => {
                run.draft
                    .world
                    .pushes
                    .clone_from(&run.started_with.world.pushes);
                run.metrics = sim.metrics();
                run.sim = sim;
                run.id = id;
                run.edited = true;
                self.view_secs = None;
                Ok(())
            }
            Err(e) => {
                run.started_with = previous;
                Err(e)
            }
        }
    }

    /// Moves drive mode's stick now, on every shown run that is driven (compared runs get the
    /// same drive): at each one's latest instant, so it joins the scenario it started with
    /// and replays, branches and links repeat it. Nothing happens while the view is in the
    /// past. Whether any run took the move.
    pub fn steer(&mut self, stick: [f64; 2]) -> Result<bool, SimError> {
        if self.view_secs.is_some() {
            return Ok(false);
        }
        let shown = if self.comparing { self.others.len() } else { 0 };
        let mut steered = false;
        for run in std::iter::once(&mut self.active).chain(&mut self.others[..shown]) {
            if run.sim.drive().is_none() {
                continue;
            }
            let moves = |sim: &Simulation| {
                let commands = &sim.scenario().reference.drive.commands;
                (commands.len(), commands.last().copied())
            };
            let before = moves(&run.sim);
            run.sim.steer(stick)?;
            steered = true;
            if moves(&run.sim) != before {
                let commands = &run.sim.scenario().reference.drive.commands;
                run.started_with
                    .reference
                    .drive
                    .commands
                    .clone_from(commands);
                run.draft.reference.drive.commands.clone_from(commands);
                run.edited = true;
            }
        }
        Ok(steered)
    }

    /// Recomputes the metrics of runs that moved: every frame when paused, at most five
    /// times a second while playing.
    pub fn refresh_metrics(&mut self) {
        let stale = self
            .metrics_at
            .is_none_or(|at| at.elapsed().as_secs_f64() > METRICS_INTERVAL_SECS);
        if self.clock.playing && !stale {
            return;
        }
        self.active.refresh_metrics();
        if self.comparing {
            self.others.iter_mut().for_each(Run::refresh_metrics);
        }
        self.metrics_at = Some(Instant::now());
    }

    /// Adds a compare variant running `scenario` from t = 0 and turns compare mode on;
    /// returns its slot.
    pub fn add_variant(
        &mut self,
        scenario: Scenario,
        preset: Option<String>,
    ) -> Result<usize, VariantError> {
        let slot = self.free_slot().ok_or(VariantError::Full)?;
        let sim = Simulation::new(scenario)?;
        let id = self.next_run_id();
        self.others.push(Run::new(slot, sim, preset, id));
        self.comparing = true;
        Ok(slot)
    }

    /// Removes the variant in `slot` (not the edited one).
    pub fn remove_variant(&mut self, slot: usize) {
        self.others.retain(|v| v.slot != slot);
    }

    /// Replaces all variants by the presets of `names` (the first is edited), all from t = 0,
    /// in compare mode. Says which could not be loaded.
    pub fn load_set(&mut self, names: &[&str]) -> Vec<String> {
        self.others.clear();
        self.active.slot = 0;
        let Some((first, rest)) = names.split_first() else {
            return Vec::new();
        };
        let mut failed = Vec::new();
        if let Err(e) = self.load_preset(first) {
            failed.push(format!("{first}: {e}"));
        }
        for name in rest {
            let added = preset(name)
                .map_err(VariantError::from)
                .and_then(|s| self.add_variant(s, Some((*name).to_string())));
            if let Err(e) = added {
                failed.push(format!("{name}: {e}"));
            }
        }
        self.comparing = true;
        self.reset();
        failed
    }

    /// Makes the variant in `slot` the edited one.
    pub fn edit_variant(&mut self, slot: usize) {
        if let Some(v) = self.others.iter_mut().find(|v| v.slot == slot) {
            std::mem::swap(&mut self.active, v);
            self.field_error = None;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn session(name: &str) -> Session {
        let sim = Simulation::new(preset(name).expect("preset")).expect("valid");
        Session::new(sim, Some(name.into()), Clock::default())
    }

    fn states(sim: &Simulation) -> Vec<crate::sim::model::State> {
        sim.records().iter().map(|r| r.x).collect()
    }

    /// Seeking shows an instant of the history without simulating; going live shows the
    /// latest again; neither changes the run.
    #[test]
    fn seeking_shows_the_past_and_changes_nothing() {
        let mut s = session("fig4-7-corrected");
        let _ = s.advance(2000);
        let before = states(s.simulation());
        s.seek(0.75);
        assert!(!s.is_live());
        assert_eq!(s.view_time(), 0.75);
        let shown = s.shown_index(s.active());
        assert!((s.simulation().records()[shown].t_secs - 0.75).abs() < 1e-9);
        s.seek(1e9);
        assert!(s.is_live(), "past the end is the latest instant");
        s.seek(0.3);
        s.go_live();
        assert_eq!(s.view_time(), s.latest_time());
        assert_eq!(states(s.simulation()), before);
    }

    /// A live gain edit applies from the step it was made at, and the run's history replays
    /// it exactly: the edited run equals, bit for bit, a fresh run given the same edit at the
    /// same step.
    #[test]
    fn a_live_edit_applies_from_its_step_and_replays_exactly() {
        let mut s = session("fig4-7-corrected");
        let _ = s.advance(1000);
        s.try_edit("controller.smc.k", |d| d.controller.smc.k = [0.3, 0.3]);
        assert!(s.field_error().is_none());
        let _ = s.advance(1000);
        let edited = states(s.simulation());
        let mut fresh =
            Simulation::new(preset("fig4-7-corrected").expect("preset")).expect("valid");
        for _ in 0..1000 {
            let _ = fresh.step();
        }
        let mut controller = fresh.scenario().controller;
        controller.smc.k = [0.3, 0.3];
        fresh.set_controller(controller).expect("valid");
        for _ in 0..1000 {
            let _ = fresh.step();
        }
        assert_eq!(edited, states(&fresh));
        let replayed = s.active().replay(2000).expect("replays");
        assert_eq!(states(&replayed), edited);
    }

    /// Branching at a past instant keeps the history up to it exactly, drops the rest and goes
    /// on from there with the draft's controller.
    #[test]
    fn branching_keeps_the_past_and_goes_on_with_the_current_gains() {
        let mut s = session("fig4-7-corrected");
        let _ = s.advance(3000);
        let original = states(s.simulation());
        s.seek(1.0);
        s.try_edit("controller.smc.k", |d| d.controller.smc.k = [0.4, 0.4]);
        let dropped = s.branch_here().expect("branches");
        assert!((dropped - 2.0).abs() < 1e-9, "{dropped}");
        assert!(s.is_live());
        assert!((s.latest_time() - 1.0).abs() < 1e-9);
        let kept = states(s.simulation());
        assert_eq!(kept[..], original[..kept.len()]);
        let _ = s.advance(500);
        assert_eq!(s.simulation().scenario().controller.smc.k, [0.4, 0.4]);
        assert_ne!(
            states(s.simulation())[1500],
            original[1500],
            "the new gains act"
        );
    }

    #[test]
    fn the_slow_speed_stays_in_its_range() {
        let mut s = session("fig4-7-corrected");
        for (asked, kept) in [(0.5, 0.5), (5.0, 1.0), (0.0, 0.01), (-3.0, 0.01)] {
            s.set_slow_speed(asked);
            assert_eq!(s.slow_speed(), kept, "{asked}");
        }
        s.set_slow_speed(f64::NAN);
        assert_eq!(s.slow_speed(), 0.01, "not a number changes nothing");
    }

    /// An edited preset says what changed from which preset, never the preset's own claims
    /// (a lesson step that edits its preset too: the lesson's tests).
    #[test]
    fn an_edited_preset_says_what_changed_not_what_the_preset_claims() {
        let mut s = session("fig4-7-corrected");
        let claims = s.draft().description.clone();
        assert!(!claims.is_empty());
        assert_eq!(s.description(), claims);
        s.try_edit("controller.smc.k", |d| d.controller.smc.k[0] = 0.3);
        assert_eq!(
            s.preset_name(),
            None,
            "an edited preset is no longer the preset"
        );
        let said = s.description();
        assert!(said.starts_with("Changed from “"), "{said}");
        assert!(
            said.contains("controller.smc.k[0] = 0.3 (was 0.1)"),
            "{said}"
        );
        assert!(!said.contains(&claims), "{said}");
        // A restarting edit keeps the origin too.
        s.try_edit("plant.shell_mass_kg", |d| d.plant.shell_mass_kg = 3.5);
        assert!(s.description().contains("plant.shell_mass_kg = 3.5"));
        s.load_preset("fig4-7-corrected").expect("preset");
        assert_eq!(s.description(), claims);
    }

    /// A live push lands in the scenario at the instant it was given: the pushed run equals,
    /// bit for bit, a fresh run of the scenario it now started with, and a run of the draft
    /// (what a share link carries); and it differs from the run without the push.
    #[test]
    fn a_live_push_replays_exactly() {
        let mut s = session("motor-robust-circle");
        let _ = s.advance(2000);
        let push = PushConfig {
            heading_rad: 1.0,
            impulse_ns: 1.0,
            ..PushConfig::default()
        };
        s.push_now(push).expect("push");
        assert_eq!(s.draft().world.pushes.len(), 1);
        assert!((s.draft().world.pushes[0].time_secs - 2.0).abs() < 1e-9);
        let _ = s.advance(2000);
        let pushed = states(s.simulation());

        let mut fresh = Simulation::new(s.active().started_with.clone()).expect("valid");
        let mut link = Simulation::new(s.draft().clone()).expect("valid");
        let mut plain =
            Simulation::new(preset("motor-robust-circle").expect("preset")).expect("valid");
        for _ in 0..4000 {
            let _ = fresh.step();
            let _ = link.step();
            let _ = plain.step();
        }
        assert_eq!(pushed, states(&fresh));
        assert_eq!(pushed, states(&link));
        assert_ne!(pushed, states(&plain));
        // Before the push the run is what it was (to the last bits of a different code path).
        assert!((pushed[1500] - states(&plain)[1500]).amax() < 1e-12);
    }

    /// A live drive lands in the scenario: the driven run equals, bit for bit, a fresh run of
    /// the scenario it started with and of the draft (what a share link carries), in compare
    /// mode the other driven run gets the same moves, and the past is not steered.
    #[test]
    fn a_live_drive_replays_exactly() {
        let mut s = session("robust-drive");
        let scenario = preset("robust-drive").expect("preset");
        assert!(s.add_variant(scenario, None).is_ok());
        let _ = s.advance(1000);
        assert!(s.steer([1.0, 0.0]).expect("steer"));
        let _ = s.advance(700);
        assert!(s.steer([0.0, -0.5]).expect("steer"));
        let _ = s.advance(1300);
        assert!(s.draft().reference.drive.commands.len() >= 2);
        assert_eq!(
            s.preset_name(),
            None,
            "a driven preset is no longer the preset"
        );
        let driven = states(s.simulation());
        let mut fresh = Simulation::new(s.active().started_with.clone()).expect("valid");
        let mut link = Simulation::new(s.draft().clone()).expect("valid");
        for _ in 0..3000 {
            let _ = fresh.step();
            let _ = link.step();
        }
        assert_eq!(driven, states(&fresh));
        assert_eq!(driven, states(&link));
        let other = &s.others[0];
        assert_eq!(
            other.draft.reference.drive.commands,
            s.draft().reference.drive.commands
        );
        s.seek(1.0);
        let before = s.draft().clone();
        assert!(!s.steer([-1.0, 0.0]).expect("steer"));
        assert_eq!(*s.draft(), before);
    }

    /// Runs a started check to its verdict.
    fn verdict(s: &mut Session) -> Verdict {
        s.check_challenge().expect("checkable");
        loop {
            if let Some((_, v)) = s.advance_check(0.05) {
                return v.clone();
            }
        }
    }

    /// A challenge keeps its locked fields whatever is edited or loaded, takes the allowed
    /// ones, and its check passes or fails with the answer; leaving it unlocks everything.
    #[test]
    fn a_challenge_locks_what_it_does_not_allow_and_checks_the_answer() {
        let mut s = session("fig4-7-corrected");
        let c = crate::sim::challenge::shipped("settle-in-3-s").expect("shipped");
        s.open_challenge(c.clone(), None).expect("opens");
        s.try_edit("plant.shell_mass_kg", |d| d.plant.shell_mass_kg = 5.0);
        let (field, message) = s.field_error().expect("refused").clone();
        assert_eq!(field, "plant.shell_mass_kg");
        assert!(message.starts_with("locked by the challenge"), "{message}");
        assert_eq!(s.draft().plant, c.scenario.plant);
        assert!(!verdict(&mut s).passed);
        // A pasted scenario brings only its allowed fields.
        let mut pasted = c.scenario.clone();
        pasted.plant.shell_mass_kg = 5.0;
        pasted.reference.soft_start_secs = 3.3;
        s.load_scenario(pasted).expect("loads");
        assert_eq!(s.draft().plant, c.scenario.plant);
        assert_eq!(s.draft().reference.soft_start_secs, 3.3);
        assert!(s.attempt().expect("open").verdict().is_none());
        assert!(verdict(&mut s).passed);
        s.try_edit("reference.soft_start_secs", |d| {
            d.reference.soft_start_secs = 5.0
        });
        assert!(s.field_error().is_none());
        assert!(
            s.attempt().expect("open").verdict().is_none(),
            "the answer changed"
        );
        s.leave_challenge();
        s.try_edit("plant.shell_mass_kg", |d| d.plant.shell_mass_kg = 5.0);
        assert_eq!(s.draft().plant.shell_mass_kg, 5.0);
    }

    #[test]
    fn a_push_past_the_limit_is_refused_and_changes_nothing() {
        let mut s = session("robust-circle");
        let _ = s.advance(100);
        for _ in 0..crate::sim::world::MAX_PUSHES {
            s.push_now(PushConfig::default()).expect("push");
        }
        let before = states(s.simulation());
        assert!(s.push_now(PushConfig::default()).is_err());
        assert_eq!(before, states(s.simulation()));
        assert_eq!(s.draft().world.pushes.len(), crate::sim::world::MAX_PUSHES);
    }
}
