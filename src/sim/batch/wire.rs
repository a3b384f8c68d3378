//! Runs handed to another instance of the core, a Web Worker in the browser, and their
//! outcomes handed back, without losing a bit: the run goes as the scenario's JSON (its
//! numbers in shortest round-trip form, read back exactly) and the outcome comes back in
//! `postcard`'s binary form (every `f64` as its eight bytes, NaN included).
//!
//! A worker runs a job with [`run_encoded`] exactly as [`super::run_one`] does, so an outcome
//! decoded by [`decode_outcome`] equals the outcome of the same run anywhere else.

use serde::{Deserialize, Serialize};

use super::{JobRun, RunOutcome};
use crate::{Metrics, Scenario, SimError};

/// What a worker sends back.
#[derive(Serialize, Deserialize)]
struct Reply {
    steps: u64,
    metrics: Metrics,
    failure: Option<Failure>,
}

#[derive(Serialize, Deserialize)]
enum Failure {
    Diverged {
        t_secs: f64,
        cause: String,
    },
    /// The run did not start (its scenario was rejected): the receiver, which has the
    /// scenario, gives the rejection itself.
    Setup,
}

/// A run's scenario as a worker reads it.
pub fn encode_run(scenario: &Scenario) -> String {
    // A scenario holds only plain data: serialization cannot fail.
    serde_json::to_string(scenario).unwrap_or_default()
}

/// Runs the scenario `job` (from [`encode_run`]) to the end, as [`super::run_one`] does, and
/// encodes its outcome and the steps it took for [`decode_outcome`].
pub fn run_encoded(job: &str) -> Vec<u8> {
    let Ok(scenario) = Scenario::from_json(job) else {
        return encode(&Reply {
            steps: 0,
            metrics: Metrics::not_run(),
            failure: Some(Failure::Setup),
        });
    };
    let mut run = JobRun::new(&scenario);
    let (steps, _) = run.advance(u64::MAX);
    let outcome = run.outcome();
    let failure = match outcome.error {
        None => None,
        Some(SimError::Diverged { t_secs, cause }) => Some(Failure::Diverged { t_secs, cause }),
        Some(_) => Some(Failure::Setup),
    };
    encode(&Reply {
        steps,
        metrics: outcome.metrics,
        failure,
    })
}

fn encode(reply: &Reply) -> Vec<u8> {
    // Plain data into a growing buffer: encoding cannot fail.
    postcard::to_allocvec(reply).unwrap_or_default()
}

/// The outcome of `scenario`'s run and the steps it took, from a worker's reply. A run the
/// worker could not start is set up here, so its error is this build's own message.
pub fn decode_outcome(
    reply: &[u8],
    scenario: &Scenario,
) -> Result<(RunOutcome, u64), postcard::Error> {
    let reply: Reply = postcard::from_bytes(reply)?;
    let error = match reply.failure {
        None => None,
        Some(Failure::Diverged { t_secs, cause }) => Some(SimError::Diverged { t_secs, cause }),
        Some(Failure::Setup) => return Ok((super::run_one(scenario), reply.steps)),
    };
    let outcome = RunOutcome {
        metrics: reply.metrics,
        error,
    };
    Ok((outcome, reply.steps))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    /// Debug text shows every float in shortest round-trip form, NaN as NaN.
    fn bits(outcome: &RunOutcome) -> String {
        format!("{outcome:?}")
    }

    #[test]
    fn a_run_through_the_wire_equals_the_run_here() {
        // The printed design diverges within its run; the corrected one completes.
        for (name, diverges) in [("fig4-7-corrected", false), ("fig4-7-printed", true)] {
            let scenario = presets::preset(name).unwrap();
            let direct = super::super::run_one(&scenario);
            let (wired, steps) =
                decode_outcome(&run_encoded(&encode_run(&scenario)), &scenario).unwrap();
            assert_eq!(bits(&wired), bits(&direct), "{name}");
            assert_eq!(wired.diverged(), diverges, "{name}");
            assert!(steps > 0);
        }
    }

    #[test]
    fn a_rejected_run_comes_back_with_its_rejection() {
        let mut scenario = presets::preset("fig4-7-corrected").unwrap();
        scenario.dt_secs = -1.0;
        let (wired, steps) =
            decode_outcome(&run_encoded(&encode_run(&scenario)), &scenario).unwrap();
        assert_eq!(steps, 0);
        assert_eq!(bits(&wired), bits(&super::super::run_one(&scenario)));
        assert!(wired.metrics.rms_error_m.is_nan());
    }

    #[test]
    fn a_damaged_reply_is_an_error() {
        let scenario = Scenario::default();
        assert!(decode_outcome(&[1, 2], &scenario).is_err());
    }
}
