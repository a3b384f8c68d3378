//! A challenge being answered ([`crate::sim::challenge`]): the challenge, its check while it
//! runs (in slices on the frame loop, so the page stays responsive) and the last verdict.

use web_time::Instant;

use crate::sim::batch::SlicedRunner;
use crate::sim::challenge::{Challenge, Verdict};
use crate::sim::{Scenario, SimError};

/// Steps a check takes between looks at the clock.
const SLICE_STEPS: u64 = 2000;

/// A challenge, its check in progress and its last verdict.
pub struct Attempt {
    /// The challenge.
    pub challenge: Challenge,
    /// The answer being checked, its runs and their steps in all.
    checking: Option<(Scenario, SlicedRunner, u64)>,
    /// The last check's answer and verdict.
    verdict: Option<(Scenario, Verdict)>,
}

impl Attempt {
    /// An attempt at `challenge`, not yet checked.
    pub fn new(challenge: Challenge) -> Self {
        Self {
            challenge,
            checking: None,
            verdict: None,
        }
    }

    /// Starts checking `draft`: the challenge's scenario with the allowed fields of `draft`.
    pub fn check(&mut self, draft: &Scenario) -> Result<(), SimError> {
        let answer = self.challenge.answer(draft)?;
        let runs = self.challenge.runs(&answer)?;
        let steps = runs
            .iter()
            .map(|s| (s.duration_secs / s.dt_secs).round() as u64)
            .sum();
        self.checking = Some((answer, SlicedRunner::new(runs), steps));
        Ok(())
    }

    /// How far the check has gone, 0–1, while one runs.
    pub fn progress(&self) -> Option<f64> {
        self.checking
            .as_ref()
            .map(|(_, runner, steps)| runner.progress().steps_done as f64 / (*steps).max(1) as f64)
    }

    /// Advances the check for at most `budget_secs`; the verdict when it has just finished.
    pub fn advance(&mut self, budget_secs: f64) -> Option<&(Scenario, Verdict)> {
        let (_, runner, _) = self.checking.as_mut()?;
        let start = Instant::now();
        while !runner.advance(SLICE_STEPS).finished {
            if start.elapsed().as_secs_f64() >= budget_secs {
                return None;
            }
        }
        let (answer, runner, _) = self.checking.take()?;
        let verdict = self.challenge.judge(&runner.into_results());
        self.verdict = Some((answer, verdict));
        self.verdict.as_ref()
    }

    /// The last check's answer and verdict.
    pub fn verdict(&self) -> Option<&(Scenario, Verdict)> {
        self.verdict.as_ref()
    }

    /// Forgets the last verdict (the answer changed since).
    pub fn clear_verdict(&mut self) {
        self.verdict = None;
    }
}
