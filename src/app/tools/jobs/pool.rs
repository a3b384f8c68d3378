//! Workers elsewhere that each run the core (the browser's Web Workers): the [`RunPool`] a
//! job sends its runs to, the [`Pacing`] that keeps each worker to its share of the time and
//! the [`Yielding`] that finds that share, and a job's work while it is in a pool.

use std::sync::atomic::Ordering;

use super::{Finish, Finished, JobSpec, Shared, Work};
use crate::sim::batch::tune::Tuner;
use crate::sim::batch::{RunOutcome, wire};
use crate::sim::{Scenario, SimError};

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
pub(super) struct Pooled {
    pool: Box<dyn RunPool>,
    work: PoolWork,
    /// The spec, to start over in slices if the pool fails.
    pub(super) spec: JobSpec,
    /// The share of the workers' time while the page yields ([`Pooled::pace`]).
    yielding: Yielding,
}

enum PoolWork {
    Runs {
        runs: Vec<Scenario>,
        /// The next run to send.
        next: usize,
        /// Runs sent and not back yet.
        out: usize,
        results: Vec<Option<RunOutcome>>,
        finish: Finish,
    },
    /// Nelder–Mead is sequential: one evaluation in the pool at a time.
    Tune {
        tuner: Box<Tuner>,
        current: Option<Box<Scenario>>,
    },
}

impl Pooled {
    /// `spec`'s work in `pool`.
    pub(super) fn new(spec: JobSpec, pool: Box<dyn RunPool>) -> Result<Self, SimError> {
        let work = match Work::of(&spec)? {
            Work::Runs { runs, finish } => PoolWork::Runs {
                results: vec![None; runs.len()],
                runs,
                next: 0,
                out: 0,
                finish,
            },
            Work::Tune(tuner) => PoolWork::Tune {
                tuner,
                current: None,
            },
        };
        Ok(Self {
            pool,
            work,
            spec,
            yielding: Yielding::default(),
        })
    }

    /// Workers in the pool.
    pub(super) fn workers(&self) -> usize {
        self.pool.workers()
    }

    /// Takes the replies in and sends runs to idle workers; `true` once the last reply is in.
    pub(super) fn advance(&mut self, shared: &Shared) -> anyhow::Result<bool> {
        let over = self.exchange(shared)?;
        self.yielding.sent(self.pool.busy());
        Ok(over)
    }

    /// Paces the workers after a frame of the page `interval_secs` long: while `yielding` (a
    /// software renderer playing its live view) at the share [`Yielding`] finds, otherwise
    /// flat out.
    pub(super) fn pace(&mut self, interval_secs: f64, yielding: bool) {
        let share = if yielding {
            self.yielding.frame(interval_secs, self.pool.busy())
        } else {
            1.0
        };
        self.pool.set_share(share);
    }

    fn exchange(&mut self, shared: &Shared) -> anyhow::Result<bool> {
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
    pub(super) fn finish(self) -> Finished {
        match self.work {
            PoolWork::Runs {
                results, finish, ..
            } => finish(results),
            PoolWork::Tune { tuner, .. } => Finished::Tune(Box::new(tuner.result())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
