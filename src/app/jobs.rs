//! Background work of the tools (sweeps, auto-tune, Monte Carlo): on worker threads where
//! the platform has them, otherwise sliced across frames within a time budget. Either way
//! the results are those of the core's [`crate::sim::batch`] runners, so they do not depend
//! on how the work was scheduled.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use web_time::Instant;

use crate::sim::SimError;
use crate::sim::batch::montecarlo::{MonteCarloResult, MonteCarloSpec};
use crate::sim::batch::sweep::{SweepResult, SweepSpec};
use crate::sim::batch::tune::{TuneResult, TuneSpec, Tuner};
use crate::sim::batch::{BatchSpec, JobRun, SlicedRunner, threads_for_memory};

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
    Tune(TuneResult),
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
    /// runs, see [`threads_for`]) when `threads > 0`, otherwise sliced by [`Job::advance`]
    /// (the web build, which has no threads).
    pub fn start(spec: JobSpec, threads: usize) -> Result<Self, SimError> {
        let mut job = Self {
            tool: spec.tool(),
            started: Instant::now(),
            total_steps: spec.total_steps(),
            shared: Arc::default(),
            sliced: None,
            sliced_secs: 0.0,
            thread: None,
        };
        if threads == 0 {
            job.sliced = Some(sliced(spec)?);
            return Ok(job);
        }
        // Checked here, so that a mistake reaches the panel at once.
        spec.check()?;
        let threads = threads_for(&spec, threads);
        let shared = Arc::clone(&job.shared);
        job.thread = Some(std::thread::spawn(move || {
            let result = run_on_threads(spec, threads, &shared);
            shared.finish(result.map_err(anyhow::Error::from));
        }));
        Ok(job)
    }

    /// Advances sliced work for at most `budget_secs` of wall time (nothing for threads).
    pub fn advance(&mut self, budget_secs: f64) {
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
                Sliced::Tune { tuner, .. } => Finished::Tune(tuner.result()),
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
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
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
            Ok(Finished::Tune(tuner.result()))
        }
    }
}
