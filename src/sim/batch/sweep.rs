//! Parameter sweeps: one metric over a grid of two scenario parameters.

use std::sync::atomic::{AtomicBool, AtomicUsize};

use serde::{Deserialize, Serialize};

use super::{
    BatchSpec, Metric, Param, RunOutcome, check_has_effect, check_interval, check_job,
    check_metric_window, check_total_steps, check_version, csv_float, csv_table, run_all,
    run_steps, spec_version, with_duration,
};
use crate::error::SimError;
use crate::scenario::Scenario;

/// Fewest values along an axis.
pub const MIN_AXIS_STEPS: usize = 2;
/// Most values along an axis (a grid has at most 40 × 40 cells).
pub const MAX_AXIS_STEPS: usize = 40;

/// One axis of the grid: `steps` values of `param` spaced linearly from `min` to `max`, both
/// included.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// A parameter path (see [`Param`]), e.g. `controller.smc.lambda`.
    pub param: String,
    /// First value, in the field's unit.
    pub min: f64,
    /// Last value, greater than `min`.
    pub max: f64,
    /// Number of values, 2–40.
    pub steps: usize,
}

impl Axis {
    /// The values along the axis, `min` first and `max` exactly last.
    pub fn values(&self) -> Vec<f64> {
        let last = self.steps.saturating_sub(1).max(1) as f64;
        (0..self.steps)
            .map(|i| {
                if i + 1 == self.steps {
                    self.max
                } else {
                    self.min + (self.max - self.min) * (i as f64 / last)
                }
            })
            .collect()
    }

    /// Checks the axis; errors name `prefix.param`, `prefix.min`, `prefix.max`, `prefix.steps`.
    fn check(&self, prefix: &str) -> Result<Param, SimError> {
        let param = Param::parse(&self.param, &format!("{prefix}.param"))?;
        if !(MIN_AXIS_STEPS..=MAX_AXIS_STEPS).contains(&self.steps) {
            return Err(SimError::invalid(
                format!("{prefix}.steps"),
                self.steps,
                format!("an integer in [{MIN_AXIS_STEPS}, {MAX_AXIS_STEPS}]"),
            ));
        }
        check_interval(prefix, &param, self.min, self.max)?;
        Ok(param)
    }
}

/// A sweep: `metric` of runs of `base` for every pair of values of `x` and `y`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Format version, [`super::SPEC_VERSION`].
    #[serde(default = "spec_version")]
    pub version: u32,
    /// The scenario every cell starts from.
    pub base: Scenario,
    /// The horizontal axis (columns).
    pub x: Axis,
    /// The vertical axis (rows).
    pub y: Axis,
    /// What each cell shows.
    #[serde(default)]
    pub metric: Metric,
    /// Duration of every run, s (the metrics window's end stretches to it, as with
    /// `sphere-lab run --duration`).
    pub duration_secs: f64,
}

impl BatchSpec for SweepSpec {
    const DOCUMENT: &'static str = "sweep spec";

    fn shape() -> serde_json::Value {
        serde_json::json!({ "base": Scenario::shape(), "x": {}, "y": {} })
    }

    /// [`SweepSpec::validate`], and that each axis changes the base's runs.
    fn check(&self) -> Result<(), SimError> {
        self.validate()?;
        let base = with_duration(&self.base, self.duration_secs, "sweep.duration_secs")?;
        for (axis, name) in [(&self.x, "sweep.x.param"), (&self.y, "sweep.y.param")] {
            let param = Param::parse(&axis.param, name)?;
            check_has_effect(&base, &param, (axis.min, axis.max), name)?;
        }
        Ok(())
    }
}

impl SweepSpec {
    /// Checks everything, every cell's scenario included. Errors name the spec field, e.g.
    /// `sweep.x.steps`, `sweep.y.max`, `sweep.base.plant.shell_mass_kg`.
    pub fn validate(&self) -> Result<(), SimError> {
        self.build().map(|_| ())
    }

    /// Simulation steps the whole sweep takes (every run to the end).
    pub fn total_steps(&self) -> u64 {
        let cells = (self.x.steps as u64).saturating_mul(self.y.steps as u64);
        let mut s = self.base.clone();
        s.set_duration(self.duration_secs);
        cells.saturating_mul(run_steps(&s))
    }

    /// The cells as `(x_index, y_index, scenario)`, row-major (all `x` of the first `y`
    /// first), validated.
    pub fn cells(&self) -> Result<Vec<(usize, usize, Scenario)>, SimError> {
        self.build()
    }

    /// The cells' scenarios in row-major order: the job list for [`run_all`] or
    /// [`super::SlicedRunner`].
    pub fn jobs(&self) -> Result<Vec<Scenario>, SimError> {
        Ok(self.build()?.into_iter().map(|(_, _, s)| s).collect())
    }

    /// Runs the sweep on `threads` threads (see [`run_all`]).
    pub fn run(
        &self,
        threads: usize,
        cancel: &AtomicBool,
        progress: &AtomicUsize,
    ) -> Result<SweepResult, SimError> {
        let jobs = self.jobs()?;
        Ok(SweepResult::new(
            self.clone(),
            run_all(&jobs, threads, cancel, progress),
        ))
    }

    fn build(&self) -> Result<Vec<(usize, usize, Scenario)>, SimError> {
        check_version(Self::DOCUMENT, self.version)?;
        let x = self.x.check("sweep.x")?;
        let y = self.y.check("sweep.y")?;
        if x.overlaps(&y) {
            return Err(SimError::invalid(
                "sweep.y.param",
                &self.y.param,
                format!(
                    "a parameter that sweep.x.param = {} does not set",
                    self.x.param
                ),
            ));
        }
        let base = with_duration(&self.base, self.duration_secs, "sweep.duration_secs")?;
        check_job(&base, "sweep.base", "")?;
        check_metric_window(&base, self.metric, "sweep.duration_secs")?;
        check_total_steps(
            "sweep",
            self.total_steps(),
            "x.steps × y.steps × steps per run",
        )?;
        let (xs, ys) = (self.x.values(), self.y.values());
        let mut cells = Vec::with_capacity(xs.len() * ys.len());
        for (iy, &yv) in ys.iter().enumerate() {
            for (ix, &xv) in xs.iter().enumerate() {
                let mut s = base.clone();
                x.set(&mut s, xv)?;
                y.set(&mut s, yv)?;
                let context = format!("at {} = {xv}, {} = {yv}", self.x.param, self.y.param);
                check_job(&s, "sweep.base", &context)?;
                cells.push((ix, iy, s));
            }
        }
        Ok(cells)
    }
}

/// The outcome of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepResult {
    /// The spec that produced it.
    pub spec: SweepSpec,
    /// Values along `x` (columns).
    pub x_values: Vec<f64>,
    /// Values along `y` (rows).
    pub y_values: Vec<f64>,
    /// The metric per cell, row-major: `values[y_index * x_values.len() + x_index]`; NaN for
    /// a cell cancelled or without a value (see [`Metric::of`]).
    #[serde(serialize_with = "super::serialize_figures")]
    pub values: Vec<f64>,
    /// Per cell: the run reached its duration without diverging.
    pub completed: Vec<bool>,
    /// Per cell, the whole outcome (`None` if cancelled), for other metrics and errors.
    pub outcomes: Vec<Option<RunOutcome>>,
}

impl SweepResult {
    /// Assembles the result from outcomes in the order of [`SweepSpec::jobs`].
    pub fn new(spec: SweepSpec, outcomes: Vec<Option<RunOutcome>>) -> Self {
        let metric = spec.metric;
        let value = |o: &Option<RunOutcome>| o.as_ref().map_or(f64::NAN, |o| metric.of(&o.metrics));
        Self {
            x_values: spec.x.values(),
            y_values: spec.y.values(),
            values: outcomes.iter().map(value).collect(),
            completed: outcomes
                .iter()
                .map(|o| o.as_ref().is_some_and(|o| o.metrics.completed))
                .collect(),
            outcomes,
            spec,
        }
    }

    /// The metric at one cell (NaN outside the grid).
    pub fn value(&self, x_index: usize, y_index: usize) -> f64 {
        if x_index >= self.x_values.len() {
            return f64::NAN;
        }
        self.values
            .get(y_index * self.x_values.len() + x_index)
            .copied()
            .unwrap_or(f64::NAN)
    }

    /// Another metric of every cell, row-major.
    pub fn values_of(&self, metric: Metric) -> Vec<f64> {
        self.outcomes
            .iter()
            .map(|o| o.as_ref().map_or(f64::NAN, |o| metric.of(&o.metrics)))
            .collect()
    }

    /// The cell with the best finite value among completed runs (the lowest, or the highest
    /// where [`Metric::higher_is_better`]): `(x_index, y_index, value)`.
    pub fn best(&self) -> Option<(usize, usize, f64)> {
        self.ranked(true)
    }

    /// The cell with the worst finite value among completed runs, as [`Self::best`] ranks.
    pub fn worst(&self) -> Option<(usize, usize, f64)> {
        self.ranked(false)
    }

    /// The best (or worst) finite value among completed runs, with its cell.
    fn ranked(&self, best: bool) -> Option<(usize, usize, f64)> {
        let nx = self.x_values.len();
        let lower_first = self.spec.metric.higher_is_better() != best;
        self.values
            .iter()
            .enumerate()
            .filter(|&(i, v)| v.is_finite() && self.completed[i])
            .min_by(|a, b| {
                let order = a.1.total_cmp(b.1);
                if lower_first { order } else { order.reverse() }
            })
            .map(|(i, &v)| (i % nx, i / nx, v))
    }

    /// The scenario of one cell, to open it as an individual run.
    pub fn scenario_of_cell(&self, x_index: usize, y_index: usize) -> Result<Scenario, SimError> {
        self.spec
            .cells()?
            .into_iter()
            .find(|&(ix, iy, _)| ix == x_index && iy == y_index)
            .map(|(_, _, s)| s)
            .ok_or_else(|| {
                SimError::invalid(
                    "sweep.cell",
                    format!("({x_index}, {y_index})"),
                    format!(
                        "a cell of the {} × {} grid",
                        self.x_values.len(),
                        self.y_values.len()
                    ),
                )
            })
    }

    /// CSV: a header `x_param,y_param,metric,completed` with the parameter paths and the
    /// metric's name, then one row per cell in row-major order, full precision.
    pub fn to_csv(&self) -> String {
        let nx = self.x_values.len();
        let cells =
            (0..self.values.len()).map(|i| (self.x_values[i % nx], self.y_values[i / nx], i));
        csv_table(
            cells,
            &[
                (&self.spec.x.param, &|&(x, _, _)| csv_float(x)),
                (&self.spec.y.param, &|&(_, y, _)| csv_float(y)),
                (self.spec.metric.name(), &|&(_, _, i)| {
                    csv_float(self.values[i])
                }),
                ("completed", &|&(_, _, i)| self.completed[i].to_string()),
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_values_are_linear_and_end_exactly_at_max() {
        let a = Axis {
            param: "controller.smc.lambda".into(),
            min: 0.1,
            max: 0.7,
            steps: 4,
        };
        let v = a.values();
        assert_eq!(v.len(), 4);
        assert_eq!(v[0], 0.1);
        assert_eq!(v[3], 0.7);
        assert!((v[1] - 0.3).abs() < 1e-15);
    }
}
