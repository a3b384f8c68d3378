//! Auto-tuning: a bounded Nelder–Mead search over up to eight scenario parameters for the
//! lowest cost of one run.
//!
//! The cost of a run is a pure function of its outcome ([`CostWeights::cost`]):
//!
//! `J = w_e ∫ ‖G − G_d‖² dt + w_τ ∫ ‖τ‖² dt + w_s (t − s) + p_top · N_top + p_div · d`
//!
//! with `G` the robot's true position (eq. 42), `G_d` the reference the controller tracks
//! (the desired path of eq. 43, blended in from the start when the soft start is on; the
//! error of eq. 46 but from the true rather than the estimated position), `τ = [τx, τy]` the applied motor torques (eq. 52 after saturation), both
//! integrals over the whole run (left Riemann sums at the step `dt`, as
//! [`Metrics::torque_energy_n2m2s`](crate::Metrics::torque_energy_n2m2s)), `N_top` the times a
//! pendulum went over the top, `t − s` the speed governor's progress lag at the end (how far
//! the desired point is behind the clock, s; 0 without the governor: a design that slows the
//! desired point down to shrink its errors pays for the time it loses), and `d = 0` for a completed run, `d = 2 − t_end / T` for one
//! that stopped at `t_end` of `T` (so an earlier divergence costs more, and any at least
//! `p_div`).
//!
//! The search is steppable: [`Tuner::next_job`] gives the scenario to evaluate and
//! [`Tuner::tell`] takes its outcome (run it with [`run_one`] or over several frames with a
//! [`super::SlicedRunner`]); [`Tuner::step`] does both; [`TuneSpec::run`] runs to the end.

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use super::nelder_mead::NelderMead;
use super::{
    BatchSpec, Param, RunOutcome, check_has_effect, check_interval, check_job, check_total_steps,
    check_version, run_one, run_steps, spec_version, with_duration,
};
use crate::error::SimError;
use crate::metrics::Metrics;
use crate::scenario::Scenario;

/// Most parameters one search may tune.
pub const MAX_TUNE_PARAMS: usize = 8;
/// Most Nelder–Mead iterations.
pub const MAX_TUNE_ITERATIONS: u32 = 500;
/// Largest weight or penalty.
pub const MAX_WEIGHT: f64 = 1e9;

/// The search range of one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bound {
    /// A parameter path (see [`Param`]), e.g. `controller.smc.lambda`.
    pub param: String,
    /// Lowest value tried, in the field's unit.
    pub min: f64,
    /// Highest value tried, greater than `min`.
    pub max: f64,
}

/// Weights of the cost (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CostWeights {
    /// `w_e` on `∫ ‖G − G_d‖² dt`, per m²·s. Default 1.
    pub error_weight: f64,
    /// `w_τ` on `∫ ‖τ‖² dt`, per N²·m²·s. Default 0.01.
    pub torque_weight: f64,
    /// `w_s` on the progress lag `t − s`, per s. Default 0.1.
    pub lag_weight: f64,
    /// `p_top`, added per time a pendulum went over the top. Default 10.
    pub over_top_penalty: f64,
    /// `p_div`, scaled by `2 − t_end / T` for a run that did not complete. Default 100.
    pub divergence_penalty: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self {
            error_weight: 1.0,
            torque_weight: 0.01,
            lag_weight: 0.1,
            over_top_penalty: 10.0,
            divergence_penalty: 100.0,
        }
    }
}

impl CostWeights {
    /// The cost `J` of a run of `duration_secs` (module docs); `+∞` if it is not a number.
    pub fn cost(&self, outcome: &RunOutcome, duration_secs: f64) -> f64 {
        self.cost_of(&outcome.metrics, duration_secs)
    }

    /// [`CostWeights::cost`] of a run's metrics.
    pub fn cost_of(&self, m: &Metrics, duration_secs: f64) -> f64 {
        let mut j = self.error_weight * m.error_energy_m2s
            + self.torque_weight * m.torque_energy_n2m2s
            + self.lag_weight * m.progress_lag_secs
            + self.over_top_penalty * f64::from(m.over_top_count);
        if !m.completed {
            let reached = (m.simulated_secs / duration_secs).clamp(0.0, 1.0);
            j += self.divergence_penalty * (2.0 - reached);
        }
        if j.is_nan() { f64::INFINITY } else { j }
    }

    fn check(&self) -> Result<(), SimError> {
        for (name, v) in [
            ("error_weight", self.error_weight),
            ("torque_weight", self.torque_weight),
            ("lag_weight", self.lag_weight),
            ("over_top_penalty", self.over_top_penalty),
            ("divergence_penalty", self.divergence_penalty),
        ] {
            if !(v.is_finite() && (0.0..=MAX_WEIGHT).contains(&v)) {
                return Err(SimError::invalid(
                    format!("tune.cost.{name}"),
                    v,
                    format!("a finite number in [0, {MAX_WEIGHT}]"),
                ));
            }
        }
        if self.error_weight == 0.0 && self.torque_weight == 0.0 {
            return Err(SimError::invalid(
                "tune.cost.error_weight",
                0,
                "error_weight or torque_weight greater than 0",
            ));
        }
        Ok(())
    }
}

/// An auto-tune job.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneSpec {
    /// Format version, [`super::SPEC_VERSION`].
    #[serde(default = "spec_version")]
    pub version: u32,
    /// The scenario the search starts from (its values of the parameters are the start,
    /// clamped into the bounds).
    pub base: Scenario,
    /// The parameters and their ranges, 1–8 of them, none setting the same field.
    pub params: Vec<Bound>,
    /// Weights of the cost the search minimizes.
    #[serde(default)]
    pub cost: CostWeights,
    /// Most Nelder–Mead iterations, 1–500 (each takes 1 to `params + 2` runs).
    pub max_iterations: u32,
    /// Duration of every run, s.
    pub duration_secs: f64,
}

impl BatchSpec for TuneSpec {
    const DOCUMENT: &'static str = "tune spec";

    fn shape() -> serde_json::Value {
        serde_json::json!({ "base": Scenario::shape(), "params": [{}], "cost": {} })
    }

    /// [`TuneSpec::validate`], and that each parameter changes the base's runs.
    fn check(&self) -> Result<(), SimError> {
        let (base, params) = self.prepare()?;
        for (i, (param, bound)) in params.iter().zip(&self.params).enumerate() {
            let field = format!("tune.params[{i}].param");
            check_has_effect(&base, param, (bound.min, bound.max), &field)?;
        }
        Ok(())
    }
}

impl TuneSpec {
    /// Checks everything; errors name the field, e.g. `tune.params[1].max`.
    pub fn validate(&self) -> Result<(), SimError> {
        self.prepare().map(|_| ())
    }

    /// Most simulation steps the search can take: the initial simplex (`n + 1` runs) and at
    /// most `n + 2` runs per iteration.
    pub fn total_steps(&self) -> u64 {
        let n = self.params.len() as u64;
        let runs = (n + 1).saturating_add(u64::from(self.max_iterations).saturating_mul(n + 2));
        let mut s = self.base.clone();
        s.set_duration(self.duration_secs);
        runs.saturating_mul(run_steps(&s))
    }

    /// Runs the search to the end (or until `cancel` is set between two runs).
    pub fn run(&self, cancel: &AtomicBool) -> Result<TuneResult, SimError> {
        let mut tuner = Tuner::new(self.clone())?;
        while !cancel.load(Ordering::SeqCst) && tuner.step() {}
        Ok(tuner.result())
    }

    fn prepare(&self) -> Result<(Scenario, Vec<Param>), SimError> {
        check_version(Self::DOCUMENT, self.version)?;
        if !(1..=MAX_TUNE_PARAMS).contains(&self.params.len()) {
            return Err(SimError::invalid(
                "tune.params",
                format!("{} parameters", self.params.len()),
                format!("1 to {MAX_TUNE_PARAMS} parameters"),
            ));
        }
        let mut params: Vec<Param> = Vec::with_capacity(self.params.len());
        for (i, b) in self.params.iter().enumerate() {
            let prefix = format!("tune.params[{i}]");
            let p = Param::parse(&b.param, &format!("{prefix}.param"))?;
            if let Some(j) = params.iter().position(|q| q.overlaps(&p)) {
                return Err(SimError::invalid(
                    format!("{prefix}.param"),
                    &b.param,
                    format!(
                        "a parameter that tune.params[{j}] = {} does not set",
                        params[j].path()
                    ),
                ));
            }
            check_interval(&prefix, &p, b.min, b.max)?;
            params.push(p);
        }
        if !(1..=MAX_TUNE_ITERATIONS).contains(&self.max_iterations) {
            return Err(SimError::invalid(
                "tune.max_iterations",
                self.max_iterations,
                format!("an integer in [1, {MAX_TUNE_ITERATIONS}]"),
            ));
        }
        self.cost.check()?;
        let base = with_duration(&self.base, self.duration_secs, "tune.duration_secs")?;
        check_job(&base, "tune.base", "")?;
        check_total_steps(
            "tune",
            self.total_steps(),
            "(params + 1 + max_iterations × (params + 2)) × steps per run",
        )?;
        // The corners of the box must give valid scenarios too (e.g. the pendulum stays
        // inside the shell).
        for (i, b) in self.params.iter().enumerate() {
            for v in [b.min, b.max] {
                let mut s = base.clone();
                params[i].set(&mut s, v)?;
                check_job(&s, "tune.base", &format!("at {} = {v}", b.param))?;
            }
        }
        Ok((base, params))
    }
}

/// A search in progress.
pub struct Tuner {
    spec: TuneSpec,
    base: Scenario,
    params: Vec<Param>,
    search: NelderMead,
    start_params: Vec<f64>,
    start_cost: f64,
    best_params: Vec<f64>,
    best_cost: f64,
    history: Vec<(u32, f64)>,
    evaluations: u32,
}

impl Tuner {
    /// Validates the spec and starts the search at the base scenario's values.
    pub fn new(spec: TuneSpec) -> Result<Self, SimError> {
        let (base, params) = spec.prepare()?;
        let (lo, hi): (Vec<f64>, Vec<f64>) = spec.params.iter().map(|b| (b.min, b.max)).unzip();
        let start: Vec<f64> = params
            .iter()
            .zip(&spec.params)
            .map(|(p, b)| p.get(&base).clamp(b.min, b.max))
            .collect();
        let search = NelderMead::new(&start, &lo, &hi, spec.max_iterations);
        Ok(Self {
            spec,
            base,
            params,
            search,
            start_params: start.clone(),
            start_cost: f64::NAN,
            best_params: start,
            best_cost: f64::INFINITY,
            history: Vec::new(),
            evaluations: 0,
        })
    }

    /// The scenario with the parameters set to `values` (in the order of the spec).
    pub fn scenario_of(&self, values: &[f64]) -> Result<Scenario, SimError> {
        let mut s = self.base.clone();
        for (p, &v) in self.params.iter().zip(values) {
            p.set(&mut s, v)?;
        }
        Ok(s)
    }

    /// The scenario to evaluate next, `None` once the search is over.
    pub fn next_job(&self) -> Option<Scenario> {
        self.search.ask().and_then(|x| self.scenario_of(x).ok())
    }

    /// The outcome of the run of [`next_job`](Self::next_job)'s scenario.
    pub fn tell(&mut self, outcome: &RunOutcome) {
        let Some(x) = self.search.ask().map(<[f64]>::to_vec) else {
            return;
        };
        let cost = self.spec.cost.cost(outcome, self.base.duration_secs);
        if self.evaluations == 0 {
            self.start_cost = cost;
        }
        self.evaluations += 1;
        if cost < self.best_cost || self.evaluations == 1 {
            self.best_cost = cost;
            self.best_params = x;
        }
        if self.search.tell(cost) {
            self.history
                .push((self.search.iterations(), self.best_cost));
        }
    }

    /// Runs one evaluation with [`run_one`]. `false` once the search is over.
    pub fn step(&mut self) -> bool {
        match self.next_job() {
            Some(job) => {
                let outcome = run_one(&job);
                self.tell(&outcome);
                !self.search.is_finished()
            }
            None => false,
        }
    }

    /// The search is over: `max_iterations` reached, or the simplex shrank to a point.
    pub fn is_finished(&self) -> bool {
        self.search.is_finished()
    }

    /// Completed iterations (the initial simplex is iteration 0).
    pub fn iterations(&self) -> u32 {
        self.search.iterations()
    }

    /// Runs evaluated so far.
    pub fn evaluations(&self) -> u32 {
        self.evaluations
    }

    /// `(iteration, best cost so far)` after the initial simplex and each iteration.
    pub fn history(&self) -> &[(u32, f64)] {
        &self.history
    }

    /// The result so far (final once [`is_finished`](Self::is_finished)).
    pub fn result(&self) -> TuneResult {
        TuneResult {
            spec: self.spec.clone(),
            params: self.spec.params.iter().map(|b| b.param.clone()).collect(),
            start_params: self.start_params.clone(),
            start_cost: self.start_cost,
            best_params: self.best_params.clone(),
            best_cost: self.best_cost,
            history: self.history.clone(),
            evaluations: self.evaluations,
            iterations: self.search.iterations(),
            finished: self.search.is_finished(),
            best_scenario: self.scenario_of(&self.best_params).ok(),
        }
    }
}

/// The outcome of a search.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TuneResult {
    /// The spec that produced it (`sphere-lab tune --spec` replays it).
    pub spec: TuneSpec,
    /// The parameter paths, in the order of the values below.
    pub params: Vec<String>,
    /// Where the search started (the base scenario's values, clamped into the bounds).
    pub start_params: Vec<f64>,
    /// The cost there.
    #[serde(serialize_with = "crate::metrics::figure::serialize")]
    pub start_cost: f64,
    /// The lowest-cost parameters evaluated.
    pub best_params: Vec<f64>,
    /// Their cost; a run of `best_scenario` gives exactly this.
    #[serde(serialize_with = "crate::metrics::figure::serialize")]
    pub best_cost: f64,
    /// `(iteration, best cost so far)` after the initial simplex (iteration 0) and each
    /// iteration.
    pub history: Vec<(u32, f64)>,
    /// Runs evaluated.
    pub evaluations: u32,
    /// Iterations completed.
    pub iterations: u32,
    /// The search ended (converged or at `max_iterations`) rather than being cancelled.
    pub finished: bool,
    /// The base scenario with the best parameters, to open or save.
    pub best_scenario: Option<Scenario>,
}
