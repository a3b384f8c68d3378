//! Background work of the tools (sweeps, auto-tune, Monte Carlo): on worker threads where
//! the platform has them (native), in a [`RunPool`] of workers that each run the core (the
//! browser's Web Workers), otherwise sliced across frames within a time budget. Either way
//! the results are those of the core's [`crate::sim::batch`] runners, so they do not depend
//! on how the work was scheduled: a run sent to a worker goes through
//! [`crate::sim::batch::wire`] without losing a bit.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use web_time::Instant;

use crate::sim::batch::montecarlo::{MonteCarloResult, MonteCarloSpec};
use crate::sim::batch::sweep::{SweepResult, SweepSpec};
use crate::sim::batch::tune::{TuneResult, TuneSpec, Tuner};
use crate::sim::batch::{BatchSpec, JobRun, RunOutcome, SlicedRunner, threads_for_memory, wire};
use crate::sim::{Scenario, SimError};

/// The tools that run jobs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    /// A grid of runs over two parameters.
    Sweep,
    /// Nelder–Mead on a weighted cost.
    Tune,
    /// Runs of randomly perturbed plants.
    MonteCarlo,
}

impl Tool {
    /// Its name in messages and test markers.
    pub fn label(self) -> &'static str {
        match self {
            Self::Sweep => "sweep",
            Self::Tune => "auto-tune",
            Self::MonteCarlo => "Monte Carlo",
        }
    }
}

/// What a finished job gives.
#[derive(Clone, Debug)]
pub enum Finished {
    Sweep(SweepResult),
    Tune(Box<TuneResult>),
    MonteCarlo(MonteCarloResult),
}

/// A job to start.
#[derive(Clone, Debug)]
pub enum JobSpec {
    Sweep(SweepSpec),
    Tune(TuneSpec),
    MonteCarlo(MonteCarloSpec),
}

impl JobSpec {
    /// The tool it belongs to.
    pub fn tool(&self) -> Tool {
        match self {
            Self::Sweep(_) => Tool::Sweep,
            Self::Tune(_) => Tool::Tune,
            Self::MonteCarlo(_) => Tool::MonteCarlo,
        }
    }

    fn check(&self) -> Result<(), SimError> {
        match self {
            Self::Sweep(s) => s.check(),
            Self::Tune(s) => s.check(),
            Self::MonteCarlo(s) => s.check(),
        }
    }

    /// Steps of each run (every run keeps its history while it runs).
    fn steps_per_run(&self) -> f64 {
        let (duration, base) = match self {
            Self::Sweep(s) => (s.duration_secs, &s.base),
            Self::Tune(s) => (s.duration_secs, &s.base),
            Self::MonteCarlo(s) => (s.duration_secs, &s.base),
        };
        duration / base.dt_secs
    }

    /// Simulation steps the job takes at most.
    fn total_steps(&self) -> u64 {
        match self {
            Self::Sweep(s) => s.total_steps(),
            Self::Tune(s) => s.total_steps(),
            Self::MonteCarlo(s) => s.total_steps(),
        }
    }
}

/// State shared with the worker.
#[derive(Default)]
struct Shared {
    cancel: AtomicBool,
    /// Simulation steps taken.
    steps: AtomicUsize,
    /// Auto-tune's `(iteration, best cost)` so far.
    history: Mutex<Vec<(u32, f64)>>,
    finished: Mutex<Option<anyhow::Result<Finished>>>,
}

impl Shared {
    fn finish(&self, result: anyhow::Result<Finished>) {
        if let Ok(mut slot) = self.finished.lock() {
            *slot = Some(result);
        }
    }

    fn set_history(&self, history: &[(u32, f64)]) {
        if let Ok(mut h) = self.history.lock() {
            h.clear();
            h.extend_from_slice(history);
        }
    }
}

/// Work advanced in slices on the UI thread.
enum Sliced {
    Runs {
        runner: SlicedRunner,
        finish: Box<dyn FnOnce(Vec<Option<crate::sim::batch::RunOutcome>>) -> Finished>,
    },
    Tune {
        tuner: Box<Tuner>,
        current: Option<JobRun>,
    },
}

/// What a job did: for the panel's "last job" line and the performance figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobReport {
    /// The tool that ran it.
    pub tool: Tool,
    /// Wall time from start to finish, s.
    pub wall_secs: f64,
    /// Simulation steps taken.
    pub steps: u64,
    /// Time spent simulating in slices, s (sliced work: the rest of the wall time went to
    /// drawing frames).
    pub sliced_secs: Option<f64>,
    /// Web Workers it ran in (0: threads or slices).
    pub workers: usize,
}

impl JobReport {
    /// Steps per second of wall time.
    pub fn steps_per_sec(&self) -> f64 {
        self.steps as f64 / self.wall_secs.max(1e-9)
    }

    /// Steps per second while simulating (sliced work), the single-thread throughput.
    pub fn steps_per_busy_sec(&self) -> Option<f64> {
        self.sliced_secs.map(|s| self.steps as f64 / s.max(1e-9))
    }
}

/// A running job.
pub struct Job {
    /// The tool that runs it.
    pub tool: Tool,
    started: Instant,
    total_steps: u64,
    shared: Arc<Shared>,
    sliced: Option<Sliced>,
    /// Wall time spent in slices so far, s (sliced work only).
    sliced_secs: f64,
    thread: Option<std::thread::JoinHandle<()>>,
    pooled: Option<Pooled>,
    /// Workers of the pool the job runs in (0: not in a pool).
    workers: usize,
    /// Why the job left its pool for slices on the frame loop, if it did.
    pub fell_back: Option<String>,
    /// The share of the workers' time while the page yields ([`Job::pace`]).
    yielding: Yielding,
}

/// Workers elsewhere that each run the core and take one run at a time: the browser's Web
/// Workers ([`super::workers`]). Made for each job and dropped with it (which stops them).
pub trait RunPool {
    /// Workers in the pool.
    fn workers(&self) -> usize;
    /// Whether a worker can take another run (each keeps a few queued, so that none waits
    /// for the page between runs).
    fn has_room(&self) -> bool;
    /// Sends run `id` ([`wire::encode_run`]) to the worker with the fewest queued.
    fn submit(&mut self, id: usize, run: &str) -> anyhow::Result<()>;
    /// Replies ([`wire::run_encoded`]) that arrived since the last call, with their run's id;
    /// an error when a worker failed.
    fn replies(&mut self) -> anyhow::Result<Vec<(usize, Vec<u8>)>>;
    /// The share of each worker's time that runs may take from now on, in (0, 1] (1: all of
    /// it; [`Pacing`]).
    fn set_share(&mut self, share: f64);
    /// Whether a worker has a run in flight.
    fn busy(&self) -> bool;
}

/// Keeps a worker busy for at most a share of the time, in turns: it takes runs for
/// [`Pacing::TURN_SECS`] and, once they are back, rests `turn · (1/share − 1)`, the turn
/// counted from its first run sent to its last run back. A page playing its live view on a
/// software renderer needs both cores for its frames; turns a few frames long let it tell its
/// frames with a run in flight from those without ([`Yielding`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pacing {
    /// When the current turn began, while there is one, s.
    turn_from: Option<f64>,
    /// When the worker's last run came back, s.
    replied_at: f64,
    /// When its rest ends, s.
    rested_at: f64,
}

impl Pacing {
    /// How long a turn takes runs, s.
    pub const TURN_SECS: f64 = 0.25;

    /// A run was sent at `now` (the first of a turn begins it).
    pub fn sent(&mut self, now: f64) {
        self.turn_from.get_or_insert(now);
    }

    /// A run came back at `now`.
    pub fn replied(&mut self, now: f64) {
        self.replied_at = now;
    }

    /// Whether the worker, with `queued` runs not back and `room` for another in its queue,
    /// may take one at `now` at `share` of its time (at 1, whenever there is room).
    pub fn open(&mut self, now: f64, queued: usize, room: bool, share: f64) -> bool {
        if share >= 1.0 {
            self.turn_from = None;
            return room;
        }
        match self.turn_from {
            Some(from) if now - from < Self::TURN_SECS => room,
            Some(_) if queued > 0 => false,
            Some(from) => {
                let turn = (self.replied_at - from).max(0.0);
                self.rested_at = self.replied_at + turn * (1.0 / share.max(0.05) - 1.0);
                self.turn_from = None;
                now >= self.rested_at
            }
            None => queued == 0 && now >= self.rested_at,
        }
    }
}

/// Finds the share of each worker's time ([`Pacing`]) that keeps a page playing on a software
/// renderer within [`Yielding::KEPT`] of its frame rate with no job. It learns the page's frame
/// interval while no run is in flight (`idle`) and while one is (`busy`): workers busy a share
/// `s` of the time leave the page `1 − s·(1 − idle/busy)` of its frame rate, so the share is
/// `(1 − KEPT) / (1 − idle/busy)`, at most [`Yielding::MAX`] (and never below `1 − KEPT`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Yielding {
    idle: Mean,
    busy: Mean,
    /// Whether a run was in flight when the last frame's runs had been sent.
    was_busy: bool,
}

/// A running mean that forgets: the plain mean of the first ten samples, then an exponential
/// one with a weight of 0.1 on each new sample.
#[derive(Clone, Copy, Debug, Default)]
struct Mean {
    value: f64,
    samples: u32,
}

impl Mean {
    fn add(&mut self, x: f64) {
        self.samples = self.samples.saturating_add(1);
        let weight = (1.0 / f64::from(self.samples)).max(0.1);
        self.value += weight * (x - self.value);
    }
}

impl Yielding {
    /// The share of its frame rate with no job that the page keeps.
    pub const KEPT: f64 = 0.85;
    /// The share until both intervals are known (8 frames of each).
    pub const FIRST: f64 = 0.5;
    /// Below 1, so that the workers still rest now and then and the idle interval stays known.
    pub const MAX: f64 = 0.9;
    const SAMPLES: u32 = 8;
    const PAUSE_SECS: f64 = 0.5;

    /// A frame `interval_secs` long ended, with a run in flight now or not (`busy`): the share
    /// from now on. Frames in which a turn began or ended are not counted, nor pauses (frames
    /// longer than [`Self::PAUSE_SECS`]: a hidden page, a dialog).
    pub fn frame(&mut self, interval_secs: f64, busy: bool) -> f64 {
        if interval_secs > 0.0 && interval_secs <= Self::PAUSE_SECS {
            match (self.was_busy, busy) {
                (true, true) => self.busy.add(interval_secs),
                (false, false) => self.idle.add(interval_secs),
                _ => {}
            }
        }
        self.share()
    }

    /// This frame's runs were sent: whether one is in flight.
    pub fn sent(&mut self, busy: bool) {
        self.was_busy = busy;
    }

    /// The share of each worker's time that keeps [`Self::KEPT`] of the page's frame rate.
    pub fn share(&self) -> f64 {
        if self.idle.samples < Self::SAMPLES || self.busy.samples < Self::SAMPLES {
            return Self::FIRST;
        }
        let lost = 1.0 - self.idle.value / self.busy.value;
        ((1.0 - Self::KEPT) / lost.max(f64::EPSILON)).min(Self::MAX)
    }
}

/// Makes the pool for a job.
pub type PoolFactory = Box<dyn Fn() -> anyhow::Result<Box<dyn RunPool>>>;

/// A job in a pool, with what the main thread keeps of it.
struct Pooled {
    pool: Box<dyn RunPool>,
    work: PoolWork,
    /// The spec, to start over in slices if the pool fails.
    spec: JobSpec,
}

enum PoolWork {
    Runs {
        runs: Vec<Scenario>,
        /// The next run to send.
        next: usize,
        /// Runs sent and not back yet.
        out: usize,
        results: Vec<Option<RunOutcome>>,
        finish: Box<dyn FnOnce(Vec<Option<RunOutcome>>) -> Finished>,
    },
    /// Nelder–Mead is sequential: one evaluation in the pool at a time.
    Tune {
        tuner: Box<Tuner>,
        current: Option<Box<Scenario>>,
    },
}

/// Simulation steps per slice between looks at the clock.
const SLICE_STEPS: u64 = 2_000;

/// Threads for `spec` out of `available`: as many as the runs' histories fit in memory
/// ([`threads_for_memory`]).
fn threads_for(spec: &JobSpec, available: usize) -> usize {
    threads_for_memory(spec.steps_per_run(), available)
}

impl Job {
    /// Validates `spec` and starts it: on worker threads (at most `threads`, fewer for long
    /// runs, see [`threads_for`]) when `threads > 0`, otherwise in a pool from `pool` (the
    /// web build's Web Workers), otherwise, or when the pool cannot be made, sliced by
    /// [`Job::advance`].
    pub fn start(
        spec: JobSpec,
        threads: usize,
        pool: Option<&PoolFactory>,
    ) -> Result<Self, SimError> {
        let mut job = Self {
            tool: spec.tool(),
            started: Instant::now(),
            total_steps: spec.total_steps(),
            shared: Arc::default(),
            sliced: None,
            sliced_secs: 0.0,
            thread: None,
            pooled: None,
            workers: 0,
            fell_back: None,
            yielding: Yielding::default(),
        };
        // Checked here, so that a mistake reaches the panel at once.
        spec.check()?;
        if threads == 0 {
            match pool.map(|make| make()) {
                Some(Ok(pool)) => {
                    job.workers = pool.workers();
                    job.pooled = Some(pooled(spec, pool)?);
                }
                Some(Err(e)) => {
                    job.fell_back = Some(format!("{e:#}"));
                    job.sliced = Some(sliced(spec)?);
                }
                None => job.sliced = Some(sliced(spec)?),
            }
            return Ok(job);
        }
        let threads = threads_for(&spec, threads);
        let shared = Arc::clone(&job.shared);
        job.thread = Some(std::thread::spawn(move || {
            let result = run_on_threads(spec, threads, &shared);
            shared.finish(result.map_err(anyhow::Error::from));
        }));
        Ok(job)
    }

    /// Advances sliced work for at most `budget_secs` of wall time; collects a pool's
    /// replies and keeps its workers busy (nothing for threads). A pool that fails leaves the
    /// job to start over in slices, saying why in [`Job::fell_back`].
    pub fn advance(&mut self, budget_secs: f64) {
        if let Some(pooled) = &mut self.pooled {
            match pooled.advance(&self.shared) {
                Ok(false) => self.yielding.sent(pooled.pool.busy()),
                Ok(true) => {
                    if let Some(pooled) = self.pooled.take() {
                        self.shared.finish(Ok(pooled.finish()));
                    }
                }
                Err(e) => {
                    let spec = self.pooled.take().map(|p| p.spec);
                    self.fell_back = Some(format!("{e:#}"));
                    self.workers = 0;
                    self.shared.steps.store(0, Ordering::Relaxed);
                    match spec.map(sliced) {
                        Some(Ok(work)) => self.sliced = Some(work),
                        Some(Err(e)) => self.shared.finish(Err(e.into())),
                        None => {}
                    }
                }
            }
            return;
        }
        let Some(work) = &mut self.sliced else { return };
        let start = Instant::now();
        let mut over = false;
        while !over && start.elapsed().as_secs_f64() < budget_secs {
            let (taken, done) = match work {
                Sliced::Runs { runner, .. } => {
                    let before = runner.progress().steps_done;
                    let p = runner.advance(SLICE_STEPS);
                    (p.steps_done - before, p.finished)
                }
                Sliced::Tune { tuner, current } => advance_tune(tuner, current, SLICE_STEPS),
            };
            self.shared
                .steps
                .fetch_add(taken as usize, Ordering::Relaxed);
            over = done;
        }
        self.sliced_secs += start.elapsed().as_secs_f64();
        if let Sliced::Tune { tuner, .. } = work {
            self.shared.set_history(tuner.history());
        }
        if over && let Some(work) = self.sliced.take() {
            let finished = match work {
                Sliced::Runs { runner, finish } => finish(runner.into_results()),
                Sliced::Tune { tuner, .. } => Finished::Tune(Box::new(tuner.result())),
            };
            self.shared.finish(Ok(finished));
        }
    }

    /// The result, once the job is over (taken: a second call gives `None`). A worker that
    /// panicked ends the job with an error instead of leaving it running.
    pub fn take_finished(&mut self) -> Option<anyhow::Result<Finished>> {
        let result = self.shared.finished.lock().ok()?.take();
        let thread_over = self.thread.as_ref().is_some_and(|t| t.is_finished());
        if result.is_none() && !thread_over {
            return None;
        }
        let joined = self.thread.take().map(std::thread::JoinHandle::join);
        match (result, joined) {
            (Some(result), _) => Some(result),
            (None, Some(Err(_))) => Some(Err(anyhow::anyhow!("the worker thread panicked"))),
            (None, _) => Some(Err(anyhow::anyhow!(
                "the worker thread ended without a result"
            ))),
        }
    }

    /// Stops the work: sliced work at once, threads within a thousand steps each (waited
    /// for here).
    pub fn cancel(&mut self) {
        self.shared.cancel.store(true, Ordering::SeqCst);
        self.sliced = None;
        self.pooled = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }

    /// Whether the job runs in a pool of workers (the page then only needs to show progress).
    pub fn in_pool(&self) -> bool {
        self.pooled.is_some()
    }

    /// Paces the job's workers after a frame of the page `interval_secs` long: while
    /// `yielding` (a software renderer playing its live view) at the share [`Yielding`] finds,
    /// otherwise flat out.
    pub fn pace(&mut self, interval_secs: f64, yielding: bool) {
        if let Some(pooled) = &mut self.pooled {
            let share = if yielding {
                self.yielding.frame(interval_secs, pooled.pool.busy())
            } else {
                1.0
            };
            pooled.pool.set_share(share);
        }
    }

    /// Share done, 0–1.
    pub fn fraction(&self) -> f64 {
        let steps = self.shared.steps.load(Ordering::Relaxed) as f64;
        (steps / self.total_steps.max(1) as f64).clamp(0.0, 1.0)
    }

    /// How the job went so far.
    pub fn report(&self) -> JobReport {
        JobReport {
            tool: self.tool,
            wall_secs: self.elapsed_secs(),
            steps: self.steps_done() as u64,
            sliced_secs: (self.sliced_secs > 0.0).then_some(self.sliced_secs),
            workers: self.workers,
        }
    }

    /// Simulation steps taken so far.
    pub fn steps_done(&self) -> usize {
        self.shared.steps.load(Ordering::Relaxed)
    }

    /// Seconds since the start.
    pub fn elapsed_secs(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    /// Estimated seconds left (auto-tune may end early: it is a bound).
    pub fn eta_secs(&self) -> Option<f64> {
        let f = self.fraction();
        (f > 0.01).then(|| self.elapsed_secs() * (1.0 - f) / f)
    }

    /// Auto-tune's best cost per iteration so far.
    pub fn history(&self) -> Vec<(u32, f64)> {
        self.shared
            .history
            .lock()
            .map(|h| h.clone())
            .unwrap_or_default()
    }
}

impl Drop for Job {
    fn drop(&mut self) {
        self.cancel();
    }
}

fn sliced(spec: JobSpec) -> Result<Sliced, SimError> {
    Ok(match spec {
        JobSpec::Sweep(spec) => {
            let runner = SlicedRunner::new(spec.jobs()?);
            Sliced::Runs {
                runner,
                finish: Box::new(move |outcomes| Finished::Sweep(SweepResult::new(spec, outcomes))),
            }
        }
        JobSpec::MonteCarlo(spec) => {
            let jobs = spec.jobs()?;
            let runner = SlicedRunner::new(jobs.clone());
            Sliced::Runs {
                runner,
                finish: Box::new(move |outcomes| {
                    Finished::MonteCarlo(MonteCarloResult::new(spec, &jobs, outcomes))
                }),
            }
        }
        JobSpec::Tune(spec) => Sliced::Tune {
            tuner: Box::new(Tuner::new(spec)?),
            current: None,
        },
    })
}

fn pooled(spec: JobSpec, pool: Box<dyn RunPool>) -> Result<Pooled, SimError> {
    let runs = |runs: Vec<Scenario>, finish| PoolWork::Runs {
        results: vec![None; runs.len()],
        runs,
        next: 0,
        out: 0,
        finish,
    };
    let work = match &spec {
        JobSpec::Sweep(s) => {
            let s = s.clone();
            runs(
                s.jobs()?,
                Box::new(move |outcomes| Finished::Sweep(SweepResult::new(s, outcomes))),
            )
        }
        JobSpec::MonteCarlo(s) => {
            let (s, jobs) = (s.clone(), s.jobs()?);
            let finish: Box<dyn FnOnce(_) -> _> = {
                let jobs = jobs.clone();
                Box::new(move |outcomes| {
                    Finished::MonteCarlo(MonteCarloResult::new(s, &jobs, outcomes))
                })
            };
            runs(jobs, finish)
        }
        JobSpec::Tune(s) => PoolWork::Tune {
            tuner: Box::new(Tuner::new(s.clone())?),
            current: None,
        },
    };
    Ok(Pooled { pool, work, spec })
}

impl Pooled {
    /// Takes the replies in and sends runs to idle workers; `true` once the last reply is in.
    fn advance(&mut self, shared: &Shared) -> anyhow::Result<bool> {
        let replies = self.pool.replies()?;
        let decode = |reply: &[u8], run: &Scenario| {
            let (outcome, steps) = wire::decode_outcome(reply, run)
                .map_err(|e| anyhow::anyhow!("a worker's reply is damaged: {e}"))?;
            shared.steps.fetch_add(steps as usize, Ordering::Relaxed);
            anyhow::Ok(outcome)
        };
        match &mut self.work {
            PoolWork::Runs {
                runs,
                next,
                out,
                results,
                ..
            } => {
                for (id, reply) in replies {
                    let run = runs
                        .get(id)
                        .ok_or_else(|| anyhow::anyhow!("a worker replied for run {id}"))?;
                    results[id] = Some(decode(&reply, run)?);
                    *out -= 1;
                }
                while *next < runs.len() && self.pool.has_room() {
                    self.pool.submit(*next, &wire::encode_run(&runs[*next]))?;
                    (*next, *out) = (*next + 1, *out + 1);
                }
                Ok(*next == runs.len() && *out == 0)
            }
            PoolWork::Tune { tuner, current } => {
                for (_, reply) in replies {
                    if let Some(run) = current.take() {
                        tuner.tell(&decode(&reply, &run)?);
                        shared.set_history(tuner.history());
                    }
                }
                if current.is_none()
                    && !tuner.is_finished()
                    && let Some(run) = tuner.next_job()
                {
                    self.pool.submit(0, &wire::encode_run(&run))?;
                    *current = Some(Box::new(run));
                }
                Ok(current.is_none())
            }
        }
    }

    /// The result (once [`Pooled::advance`] said every reply is in).
    fn finish(self) -> Finished {
        match self.work {
            PoolWork::Runs {
                results, finish, ..
            } => finish(results),
            PoolWork::Tune { tuner, .. } => Finished::Tune(Box::new(tuner.result())),
        }
    }
}

/// One slice of auto-tune: evaluations run through [`JobRun`] as everywhere else.
fn advance_tune(tuner: &mut Tuner, current: &mut Option<JobRun>, max_steps: u64) -> (u64, bool) {
    if current.is_none() {
        match tuner.next_job() {
            Some(job) => *current = Some(JobRun::new(&job)),
            None => return (0, true),
        }
    }
    let Some(run) = current else { return (0, true) };
    let (taken, over) = run.advance(max_steps);
    if over {
        tuner.tell(&run.outcome());
        *current = None;
    }
    (taken, tuner.is_finished())
}

fn run_on_threads(spec: JobSpec, threads: usize, shared: &Shared) -> Result<Finished, SimError> {
    match spec {
        JobSpec::Sweep(spec) => spec
            .run(threads, &shared.cancel, &shared.steps)
            .map(Finished::Sweep),
        JobSpec::MonteCarlo(spec) => spec
            .run(threads, &shared.cancel, &shared.steps)
            .map(Finished::MonteCarlo),
        JobSpec::Tune(spec) => {
            // Nelder–Mead is sequential: one thread, evaluated as the sliced form does.
            let mut tuner = Tuner::new(spec)?;
            let mut current = None;
            while !shared.cancel.load(Ordering::SeqCst) {
                let (taken, over) = advance_tune(&mut tuner, &mut current, 1_000);
                shared.steps.fetch_add(taken as usize, Ordering::Relaxed);
                if current.is_none() {
                    shared.set_history(tuner.history());
                }
                if over {
                    break;
                }
            }
            Ok(Finished::Tune(Box::new(tuner.result())))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::batch::sweep::Axis;
    use crate::sim::batch::tune::{Bound, CostWeights};
    use crate::sim::batch::{Metric, SPEC_VERSION};
    use crate::sim::presets::preset;

    /// A pool that runs each run as it is sent, through the wire as a Web Worker does, and
    /// hands the replies back in reverse order; optionally failing at its `fail_at`th look.
    struct InlinePool {
        workers: usize,
        busy: usize,
        replies: Vec<(usize, Vec<u8>)>,
        looks: usize,
        fail_at: Option<usize>,
    }

    impl RunPool for InlinePool {
        fn workers(&self) -> usize {
            self.workers
        }
        fn has_room(&self) -> bool {
            self.busy < self.workers
        }
        fn submit(&mut self, id: usize, run: &str) -> anyhow::Result<()> {
            self.busy += 1;
            self.replies.push((id, wire::run_encoded(run)));
            Ok(())
        }
        fn replies(&mut self) -> anyhow::Result<Vec<(usize, Vec<u8>)>> {
            self.looks += 1;
            if self.fail_at == Some(self.looks) {
                anyhow::bail!("worker 1: out of memory");
            }
            self.busy = 0;
            Ok(std::mem::take(&mut self.replies)
                .into_iter()
                .rev()
                .collect())
        }
        fn set_share(&mut self, _share: f64) {}
        fn busy(&self) -> bool {
            self.busy > 0
        }
    }

    /// The share follows what a run costs the page: [`Yielding::FIRST`] until both intervals
    /// are known, the most when a run costs the page nothing, and otherwise the share that
    /// keeps 85 % of its frame rate.
    #[test]
    fn the_share_keeps_the_page_frame_rate() {
        let frames = |y: &mut Yielding, interval: f64, busy: bool, n: usize| {
            for _ in 0..n {
                y.sent(busy);
                y.frame(interval, busy);
            }
        };
        let mut y = Yielding::default();
        frames(&mut y, 0.04, false, 20);
        assert_eq!(y.share(), Yielding::FIRST, "no busy frame yet");
        // Frames in which a run began or ended are not counted.
        y.sent(false);
        y.frame(1.0, true);
        y.sent(true);
        y.frame(1.0, false);
        frames(&mut y, 0.04, true, 20);
        assert_eq!(y.share(), Yielding::MAX, "a run costs the page nothing");
        // Runs that double the frame interval: 0.3, which keeps 1 − 0.3 · (1 − 1/2) = 85 %.
        frames(&mut y, 0.08, true, 200);
        let share = y.share();
        assert!((share - 0.3).abs() < 1e-6, "{share}");
        // Ten times the interval: 0.15 / 0.9.
        frames(&mut y, 0.4, true, 200);
        assert!((y.share() - 0.15 / 0.9).abs() < 1e-6, "{}", y.share());
        // Bad intervals and pauses are not counted.
        frames(&mut y, f64::NAN, true, 5);
        frames(&mut y, -1.0, false, 5);
        frames(&mut y, 5.0, false, 5);
        assert!((y.share() - 0.15 / 0.9).abs() < 1e-6);
    }

    #[test]
    fn a_paced_worker_rests_for_its_share() {
        let mut p = Pacing::default();
        assert!(
            p.open(10.0, 3, true, 1.0),
            "flat out: room is all that counts"
        );
        assert!(!p.open(10.0, 3, false, 1.0));
        // At 0.4 a turn takes runs for 0.25 s…
        assert!(p.open(10.0, 0, true, 0.4));
        p.sent(10.0);
        p.replied(10.1);
        assert!(p.open(10.2, 0, true, 0.4));
        p.sent(10.2);
        assert!(!p.open(10.26, 1, true, 0.4), "the turn is over");
        p.replied(10.3);
        // …and, its runs back, the worker rests 0.3 s · (1/0.4 − 1) = 0.45 s.
        assert!(!p.open(10.3, 0, true, 0.4));
        assert!(!p.open(10.74, 0, true, 0.4));
        assert!(p.open(10.76, 0, true, 0.4));
    }

    fn pool(fail_at: Option<usize>) -> PoolFactory {
        Box::new(move || {
            Ok(Box::new(InlinePool {
                workers: 3,
                busy: 0,
                replies: Vec::new(),
                looks: 0,
                fail_at,
            }) as Box<dyn RunPool>)
        })
    }

    fn base() -> Scenario {
        let mut s = preset("fig4-7-corrected").unwrap();
        s.observer.rbf.enabled = false;
        s.metrics.window_start_secs = 0.5;
        s
    }

    fn specs() -> [JobSpec; 3] {
        let axis = |param: &str, min, max| Axis {
            param: param.into(),
            min,
            max,
            steps: 3,
        };
        [
            JobSpec::Sweep(SweepSpec {
                version: SPEC_VERSION,
                base: base(),
                x: axis("controller.smc.lambda", 20.0, 70.0),
                y: axis("controller.smc.gamma", 10.0, 40.0),
                metric: Metric::RmsError,
                duration_secs: 1.0,
            }),
            JobSpec::MonteCarlo(MonteCarloSpec {
                version: SPEC_VERSION,
                base: base(),
                runs: 5,
                spread_percent: 10.0,
                random_noise_seeds: true,
                seed: 3,
                metric: Metric::RmsError,
                duration_secs: 1.0,
            }),
            JobSpec::Tune(TuneSpec {
                version: SPEC_VERSION,
                base: base(),
                params: vec![Bound {
                    param: "controller.smc.lambda".into(),
                    min: 5.0,
                    max: 100.0,
                }],
                cost: CostWeights::default(),
                max_iterations: 4,
                duration_secs: 1.0,
            }),
        ]
    }

    fn finish(mut job: Job) -> (String, Job) {
        for _ in 0..100_000 {
            job.advance(0.01);
            if let Some(result) = job.take_finished() {
                return (format!("{:?}", result.unwrap()), job);
            }
            std::thread::sleep(std::time::Duration::from_micros(200));
        }
        panic!("the {} did not finish", job.tool.label());
    }

    #[test]
    fn a_job_in_a_pool_equals_the_job_on_a_thread_bit_for_bit() {
        for spec in specs() {
            let (on_thread, thread_job) = finish(Job::start(spec.clone(), 1, None).unwrap());
            let (in_pool, job) = finish(Job::start(spec.clone(), 0, Some(&pool(None))).unwrap());
            assert_eq!(in_pool, on_thread, "{}", spec.tool().label());
            assert_eq!(job.report().workers, 3);
            assert_eq!(job.steps_done(), thread_job.steps_done());
            assert!(job.steps_done() > 0);
            assert!(job.fell_back.is_none());
        }
    }

    #[test]
    fn a_pool_that_fails_leaves_the_job_to_slices_with_the_reason() {
        for spec in specs() {
            let (on_thread, _) = finish(Job::start(spec.clone(), 1, None).unwrap());
            let mut job = Job::start(spec.clone(), 0, Some(&pool(Some(2)))).unwrap();
            job.advance(0.01);
            job.advance(0.01);
            assert_eq!(job.fell_back.as_deref(), Some("worker 1: out of memory"));
            assert_eq!((job.report().workers, job.steps_done()), (0, 0));
            let (sliced, job) = finish(job);
            assert_eq!(sliced, on_thread, "{}", spec.tool().label());
            assert!(job.report().sliced_secs.is_some());
        }
        let broken: PoolFactory = Box::new(|| anyhow::bail!("Worker is not defined"));
        let job = Job::start(specs()[0].clone(), 0, Some(&broken)).unwrap();
        assert_eq!(job.fell_back.as_deref(), Some("Worker is not defined"));
        let (_, job) = finish(job);
        assert_eq!(job.report().workers, 0);
    }
}
