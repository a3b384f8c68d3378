//! Monte Carlo robustness: many runs of one design against randomly perturbed plants.
//!
//! Run `i` scales each physical plant parameter — shell mass `Ms`, pendulum mass `Mp`, shell
//! radius `ρ`, pendulum length `h` (and with them the inertias of eq. 12) — by an independent
//! factor uniform in `[1 − s, 1 + s]`, `s = spread_percent / 100`, drawn from a PCG64 seeded by
//! `(seed, i)` alone, so the draws do not depend on the order or the thread that runs them.
//! The nominal model (observer and controller) stays at the base scenario's nominal values
//! (the mismatch percentages are recomputed; equal up to rounding), so every run is a model
//! mismatch. A draw that puts the pendulum outside the shell is drawn again from the same
//! stream. Gravity is not varied.

use std::sync::atomic::{AtomicBool, AtomicUsize};

use rand::Rng;
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::{
    BatchSpec, Metric, RunOutcome, check_job, check_metric_window, check_total_steps,
    check_version, csv_float, csv_table, run_all, run_steps, spec_version, with_duration,
};
use crate::error::SimError;
use crate::params::RobotParams;
use crate::scenario::Scenario;

/// Most runs in one study.
pub const MAX_RUNS: u32 = 10_000;
/// Largest spread, %.
pub const MAX_SPREAD_PERCENT: f64 = 50.0;
/// Draws tried per run before giving up on a plant with the pendulum inside the shell.
const MAX_DRAWS: u32 = 64;
/// The PCG stream of every run (the run is told apart by the state).
const STREAM: u128 = 0xa02b_dbf7_bb3c_0a7a_c28f_a16a_64ab_f96b;

/// A Monte Carlo study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Format version, [`super::SPEC_VERSION`].
    #[serde(default = "spec_version")]
    pub version: u32,
    /// The design under test and its nominal plant.
    pub base: Scenario,
    /// Number of runs, 1–10 000.
    pub runs: u32,
    /// Half-width of the uniform spread of each plant parameter, % of its base value, 0–50.
    pub spread_percent: f64,
    /// Give each run its own noise seed (drawn from its stream); otherwise all runs use the
    /// base scenario's. Only matters with noise on.
    #[serde(default)]
    pub random_noise_seeds: bool,
    /// Seed of the study.
    #[serde(default)]
    pub seed: u64,
    /// The metric of each run.
    #[serde(default)]
    pub metric: Metric,
    /// Duration of every run, s.
    pub duration_secs: f64,
}

impl BatchSpec for MonteCarloSpec {
    const DOCUMENT: &'static str = "Monte Carlo spec";

    fn shape() -> serde_json::Value {
        serde_json::json!({ "base": Scenario::shape() })
    }

    fn check(&self) -> Result<(), SimError> {
        self.validate().map(|_| ())
    }
}

impl MonteCarloSpec {
    /// Checks the spec (and the base scenario); errors name the field, e.g. `montecarlo.runs`.
    pub fn validate(&self) -> Result<Scenario, SimError> {
        check_version(Self::DOCUMENT, self.version)?;
        if !(1..=MAX_RUNS).contains(&self.runs) {
            return Err(SimError::invalid(
                "montecarlo.runs",
                self.runs,
                format!("an integer in [1, {MAX_RUNS}]"),
            ));
        }
        if !(self.spread_percent.is_finite()
            && (0.0..=MAX_SPREAD_PERCENT).contains(&self.spread_percent))
        {
            return Err(SimError::invalid(
                "montecarlo.spread_percent",
                self.spread_percent,
                format!("a finite number in [0, {MAX_SPREAD_PERCENT}]"),
            ));
        }
        let base = with_duration(&self.base, self.duration_secs, "montecarlo.duration_secs")?;
        check_job(&base, "montecarlo.base", "")?;
        check_metric_window(&base, self.metric, "montecarlo.duration_secs")?;
        check_total_steps("montecarlo", self.total_steps(), "runs × steps per run")?;
        Ok(base)
    }

    /// Simulation steps the whole study takes.
    pub fn total_steps(&self) -> u64 {
        let mut s = self.base.clone();
        s.set_duration(self.duration_secs);
        u64::from(self.runs).saturating_mul(run_steps(&s))
    }

    /// The scenario of run `i`: the same whatever runs before or beside it.
    pub fn scenario_of_run(&self, i: u32) -> Result<Scenario, SimError> {
        let base = self.validate()?;
        if i >= self.runs {
            return Err(SimError::invalid(
                "montecarlo.run",
                i,
                format!("a run index in [0, {})", self.runs),
            ));
        }
        self.draw(&base, i)
    }

    /// Every run's scenario, by index.
    pub fn jobs(&self) -> Result<Vec<Scenario>, SimError> {
        let base = self.validate()?;
        (0..self.runs).map(|i| self.draw(&base, i)).collect()
    }

    /// Runs the study on `threads` threads (see [`run_all`]).
    pub fn run(
        &self,
        threads: usize,
        cancel: &AtomicBool,
        progress: &AtomicUsize,
    ) -> Result<MonteCarloResult, SimError> {
        let jobs = self.jobs()?;
        let outcomes = run_all(&jobs, threads, cancel, progress);
        Ok(MonteCarloResult::new(self.clone(), &jobs, outcomes))
    }

    /// Draws run `i` from the validated `base`.
    fn draw(&self, base: &Scenario, i: u32) -> Result<Scenario, SimError> {
        let mut rng = Pcg64::new((u128::from(self.seed) << 64) | u128::from(i), STREAM);
        let s = self.spread_percent / 100.0;
        let nominal = base.nominal_params();
        let p = base.plant;
        for _ in 0..MAX_DRAWS {
            let mut factor = || 1.0 + s * (2.0 * rng.random::<f64>() - 1.0);
            let plant = RobotParams {
                shell_mass_kg: p.shell_mass_kg * factor(),
                pendulum_mass_kg: p.pendulum_mass_kg * factor(),
                shell_radius_m: p.shell_radius_m * factor(),
                pendulum_length_m: p.pendulum_length_m * factor(),
                gravity_mps2: p.gravity_mps2,
            };
            if plant.pendulum_length_m >= plant.shell_radius_m {
                continue;
            }
            let mut scenario = base.clone();
            let pct = |nom: f64, plant: f64| (nom / plant - 1.0) * 100.0;
            let m = &mut scenario.nominal_mismatch;
            m.shell_mass_pct = pct(nominal.shell_mass_kg, plant.shell_mass_kg);
            m.pendulum_mass_pct = pct(nominal.pendulum_mass_kg, plant.pendulum_mass_kg);
            m.shell_radius_pct = pct(nominal.shell_radius_m, plant.shell_radius_m);
            m.pendulum_length_pct = pct(nominal.pendulum_length_m, plant.pendulum_length_m);
            if s == 0.0 {
                // No spread: exactly the base scenario.
                scenario.nominal_mismatch = base.nominal_mismatch;
            }
            scenario.plant = plant;
            if self.random_noise_seeds {
                scenario.noise.seed = rng.random::<u64>();
            }
            // A draw outside the scenario's ranges (e.g. a mismatch past its bound) is drawn
            // again, like one that puts the pendulum outside the shell.
            if check_job(&scenario, "montecarlo.base", &format!("in run {i}")).is_ok() {
                return Ok(scenario);
            }
        }
        Err(SimError::invalid(
            "montecarlo.spread_percent",
            self.spread_percent,
            format!(
                "a spread whose draws keep the pendulum inside the shell and the plant and \
                 its mismatch within their ranges (run {i}: {MAX_DRAWS} draws did not)"
            ),
        ))
    }
}

/// One run of a study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MonteCarloRun {
    /// Run index.
    pub index: u32,
    /// The plant drawn.
    pub plant: RobotParams,
    /// The noise seed used.
    pub noise_seed: u64,
    /// The spec's metric (NaN if cancelled or without a value, see [`Metric::of`]).
    #[serde(serialize_with = "crate::metrics::figure::serialize")]
    pub value: f64,
    /// Times a pendulum went over the top.
    pub over_top_count: u32,
    /// The run stopped on a divergence.
    pub diverged: bool,
    /// The run reached its duration without diverging.
    pub completed: bool,
    /// The run was executed (not cancelled).
    pub evaluated: bool,
    /// The divergence or setup error, if any.
    pub error: Option<String>,
}

/// One bin of a histogram of the metric.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Bin {
    /// Lower edge (included).
    pub lo: f64,
    /// Upper edge (included for the last bin only).
    pub hi: f64,
    /// Runs in the bin.
    pub count: u32,
    /// The run whose value is closest to the bin's centre (lowest index on a tie); `None`
    /// for an empty bin.
    pub representative_run: Option<u32>,
}

/// The outcome of a study.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MonteCarloResult {
    /// The spec the study ran.
    pub spec: MonteCarloSpec,
    /// Every run, by index.
    pub runs: Vec<MonteCarloRun>,
}

impl MonteCarloResult {
    /// Assembles the result from the jobs and their outcomes (both by run index).
    pub fn new(spec: MonteCarloSpec, jobs: &[Scenario], outcomes: Vec<Option<RunOutcome>>) -> Self {
        let runs = jobs
            .iter()
            .zip(outcomes)
            .enumerate()
            .map(|(i, (job, outcome))| {
                let m = outcome.as_ref().map(|o| &o.metrics);
                MonteCarloRun {
                    index: i as u32,
                    plant: job.plant,
                    noise_seed: job.noise.seed,
                    value: m.map_or(f64::NAN, |m| spec.metric.of(m)),
                    over_top_count: m.map_or(0, |m| m.over_top_count),
                    diverged: outcome.as_ref().is_some_and(RunOutcome::diverged),
                    completed: m.is_some_and(|m| m.completed),
                    evaluated: outcome.is_some(),
                    error: outcome.and_then(|o| o.error).map(|e| e.to_string()),
                }
            })
            .collect();
        Self { spec, runs }
    }

    fn evaluated(&self) -> impl Iterator<Item = &MonteCarloRun> {
        self.runs.iter().filter(|r| r.evaluated)
    }

    /// Share of the evaluated runs in which a pendulum went over the top, 0–1 (NaN if none
    /// was evaluated).
    pub fn share_over_top(&self) -> f64 {
        self.share(|r| r.over_top_count > 0)
    }

    /// Share of the evaluated runs that diverged, 0–1 (NaN if none was evaluated).
    pub fn share_diverged(&self) -> f64 {
        self.share(|r| r.diverged)
    }

    fn share(&self, pick: impl Fn(&MonteCarloRun) -> bool) -> f64 {
        let n = self.evaluated().count();
        if n == 0 {
            return f64::NAN;
        }
        self.evaluated().filter(|r| pick(r)).count() as f64 / n as f64
    }

    /// A histogram of the finite metric values in `bins` (1–1000) equal bins from the smallest
    /// to the largest value. Empty if no value is finite; one bin of zero width if all are
    /// equal.
    pub fn histogram(&self, bins: usize) -> Vec<Bin> {
        let bins = bins.clamp(1, 1000);
        let values: Vec<(u32, f64)> = self
            .evaluated()
            .filter(|r| r.value.is_finite())
            .map(|r| (r.index, r.value))
            .collect();
        let Some(lo) = values.iter().map(|v| v.1).reduce(f64::min) else {
            return Vec::new();
        };
        let hi = values.iter().map(|v| v.1).fold(lo, f64::max);
        let bins = if hi > lo { bins } else { 1 };
        let width = (hi - lo) / bins as f64;
        let mut out: Vec<Bin> = (0..bins)
            .map(|k| Bin {
                lo: lo + width * k as f64,
                hi: if k + 1 == bins {
                    hi
                } else {
                    lo + width * (k + 1) as f64
                },
                count: 0,
                representative_run: None,
            })
            .collect();
        let mut closest = vec![f64::INFINITY; bins];
        for &(index, v) in &values {
            let k = if width > 0.0 {
                (((v - lo) / width) as usize).min(bins - 1)
            } else {
                0
            };
            let bin = &mut out[k];
            bin.count += 1;
            let distance = (v - 0.5 * (bin.lo + bin.hi)).abs();
            if distance < closest[k] {
                closest[k] = distance;
                bin.representative_run = Some(index);
            }
        }
        out
    }

    /// The scenario of run `i`, to re-run it exactly.
    pub fn scenario_of_run(&self, i: u32) -> Result<Scenario, SimError> {
        self.spec.scenario_of_run(i)
    }

    /// CSV: one row per run with the drawn plant, the metric (named in the header), the over-
    /// the-top count and the flags.
    pub fn to_csv(&self) -> String {
        csv_table(
            &self.runs,
            &[
                ("run", &|r: &&MonteCarloRun| r.index.to_string()),
                ("shell_mass_kg", &|r| csv_float(r.plant.shell_mass_kg)),
                ("pendulum_mass_kg", &|r| csv_float(r.plant.pendulum_mass_kg)),
                ("shell_radius_m", &|r| csv_float(r.plant.shell_radius_m)),
                ("pendulum_length_m", &|r| {
                    csv_float(r.plant.pendulum_length_m)
                }),
                ("noise_seed", &|r| r.noise_seed.to_string()),
                (self.spec.metric.name(), &|r| csv_float(r.value)),
                ("over_top_count", &|r| r.over_top_count.to_string()),
                ("diverged", &|r| r.diverged.to_string()),
                ("completed", &|r| r.completed.to_string()),
            ],
        )
    }
}
