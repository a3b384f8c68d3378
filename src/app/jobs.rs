//! Background work of the tools (sweeps, auto-tune, Monte Carlo): on worker threads where
//! the platform has them, otherwise sliced across frames within a time budget. Either way
//! the results are those of the core's [`crate::sim::batch`] runners, so they do not depend
//! on how the work was scheduled.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use web_time::Instant;

use crate::sim::SimError;
#[cfg(not(target_arch = "wasm32"))]
use crate::sim::batch::BatchSpec;
use crate::sim::batch::montecarlo::{MonteCarloResult, MonteCarloSpec};
use crate::sim::batch::sweep::{SweepResult, SweepSpec};
use crate::sim::batch::tune::{TuneResult, TuneSpec, Tuner};
use crate::sim::batch::{JobRun, SlicedRunner};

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
    pub fn kind(&self) -> &'static str {
        match self {
            Self::Sweep(_) => "sweep",
            Self::Tune(_) => "auto-tune",
            Self::MonteCarlo(_) => "Monte Carlo",
        }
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
    finished: Mutex<Option<Result<Finished, SimError>>>,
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
    pub kind: &'static str,
    pub wall_secs: f64,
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
    pub kind: &'static str,
    started: Instant,
    total_steps: u64,
    shared: Arc<Shared>,
    sliced: Option<Sliced>,
    /// Wall time spent in slices so far, s (sliced work only).
    sliced_secs: f64,
    #[cfg(not(target_arch = "wasm32"))]
    thread: Option<std::thread::JoinHandle<()>>,
}

/// Simulation steps per slice between looks at the clock.
const SLICE_STEPS: u64 = 2_000;

impl Job {
    /// Validates `spec` and starts it: on `threads` worker threads when `threads > 0`,
    /// otherwise sliced by [`Job::advance`].
    pub fn start(spec: JobSpec, threads: usize) -> Result<Self, SimError> {
        let kind = spec.kind();
        let total_steps = spec.total_steps();
        let shared = Arc::new(Shared::default());
        let mut job = Self {
            kind,
            started: Instant::now(),
            total_steps,
            shared: Arc::clone(&shared),
            sliced: None,
            sliced_secs: 0.0,
            #[cfg(not(target_arch = "wasm32"))]
            thread: None,
        };
        if threads == 0 {
            job.sliced = Some(sliced(spec)?);
            return Ok(job);
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            // Validate here, so errors reach the panel at once rather than from the thread.
            validate(&spec)?;
            job.thread = Some(std::thread::spawn(move || {
                let result = run_on_threads(spec, threads, &shared);
                if let Ok(mut slot) = shared.finished.lock() {
                    *slot = Some(result);
                }
            }));
            Ok(job)
        }
        #[cfg(target_arch = "wasm32")]
        {
            job.sliced = Some(sliced(spec)?);
            Ok(job)
        }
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
        if let Sliced::Tune { tuner, .. } = work
            && let Ok(mut h) = self.shared.history.lock()
        {
            h.clone_from(&tuner.history().to_vec());
        }
        if over && let Some(work) = self.sliced.take() {
            let finished = match work {
                Sliced::Runs { runner, finish } => finish(runner.into_results()),
                Sliced::Tune { tuner, .. } => Finished::Tune(tuner.result()),
            };
            if let Ok(mut slot) = self.shared.finished.lock() {
                *slot = Some(Ok(finished));
            }
        }
    }

    /// The result, once the job is over (taken: a second call gives `None`).
    pub fn take_finished(&mut self) -> Option<Result<Finished, SimError>> {
        let result = self.shared.finished.lock().ok()?.take();
        #[cfg(not(target_arch = "wasm32"))]
        if result.is_some()
            && let Some(thread) = self.thread.take()
        {
            let _ = thread.join();
        }
        result
    }

    /// Stops the work: sliced work at once, threads within a thousand steps each (waited
    /// for here).
    pub fn cancel(&mut self) {
        self.shared.cancel.store(true, Ordering::SeqCst);
        self.sliced = None;
        #[cfg(not(target_arch = "wasm32"))]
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
            kind: self.kind,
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

#[cfg(not(target_arch = "wasm32"))]
fn validate(spec: &JobSpec) -> Result<(), SimError> {
    match spec {
        JobSpec::Sweep(s) => s.check(),
        JobSpec::Tune(s) => s.check(),
        JobSpec::MonteCarlo(s) => s.check(),
    }
}

#[cfg(not(target_arch = "wasm32"))]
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
                if current.is_none()
                    && let Ok(mut h) = shared.history.lock()
                {
                    h.clone_from(&tuner.history().to_vec());
                }
                if over {
                    break;
                }
            }
            Ok(Finished::Tune(tuner.result()))
        }
    }
}
