//! The scenario: one serializable, versioned description that fully determines a run, and
//! its validation.

use serde::{Deserialize, Serialize};

use super::control::{ControllerConfig, ControllerKind, ZetaChoice};
use super::error::SimError;
use super::feasibility::{DEFAULT_MAX_TILT_RAD, check_tilt_limit};
use super::model::Model;
use super::noise::NoiseConfig;
use super::observer::ObserverConfig;
use super::params::{InputMap, ParamMismatch, RobotParams};
use super::reference::ReferenceConfig;

/// The scenario format this build reads and writes.
pub const SCENARIO_VERSION: u32 = 1;
/// Most steps one run may take (history length); 600 s at 1 ms.
pub const MAX_STEPS: f64 = 600_000.0;
/// Largest scenario text accepted, bytes.
pub const MAX_SCENARIO_BYTES: usize = 256 * 1024;
/// Largest `|p| · dt` of an observer pole: RK4 is accurate well inside its stability limit.
pub const MAX_POLE_STEP: f64 = 0.5;

/// Initial conditions of the plant and of the observer's estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct InitialConditions {
    /// `G(0) = [X, Y]`, m. Paper (figs. 4–9): [0.5, 0].
    pub position_m: [f64; 2],
    /// `Ġ(0)`, m/s.
    pub velocity_mps: [f64; 2],
    /// Pendulum tilts `[δx, δy]`, rad (0 hangs straight down).
    pub tilt_rad: [f64; 2],
    /// Tilt rates, rad/s.
    pub tilt_rate_radps: [f64; 2],
    /// Observer's initial error in the tilts `δ̂ − δ`, rad.
    pub estimate_tilt_error_rad: [f64; 2],
    /// Observer's initial error in the tilt rates, rad/s.
    pub estimate_tilt_rate_error_radps: [f64; 2],
    /// Observer's initial error in the position `Ĝ − G`, m.
    pub estimate_position_error_m: [f64; 2],
}

/// Window and threshold of the run's metrics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MetricsConfig {
    /// Start of the window for RMS and max errors, s.
    pub window_start_secs: f64,
    /// End of the window, s (clipped to the run's duration).
    pub window_end_secs: f64,
    /// Settling threshold on the tracking error, m.
    pub settle_threshold_m: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            window_start_secs: 5.0,
            window_end_secs: 20.0,
            settle_threshold_m: 0.01,
        }
    }
}

/// Everything that determines a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scenario {
    /// Format version, [`SCENARIO_VERSION`].
    pub version: u32,
    /// Short name (a preset's name, or the user's).
    pub name: String,
    /// What the scenario shows, in a few sentences.
    pub description: String,
    /// The plant's parameters.
    pub plant: RobotParams,
    /// The nominal model (observer and controller) relative to the plant.
    pub nominal_mismatch: ParamMismatch,
    pub input_map: InputMap,
    pub reference: ReferenceConfig,
    pub initial: InitialConditions,
    pub observer: ObserverConfig,
    pub controller: ControllerConfig,
    pub noise: NoiseConfig,
    /// Integration and sampling step, s. Paper: 0.001.
    pub dt_secs: f64,
    /// Simulated time, s.
    pub duration_secs: f64,
    /// Tilt limit `δ_max` of the pendulum, rad: the feasibility check, the speed governor and
    /// the tilt cascade keep within it. Default 1.
    pub max_tilt_rad: f64,
    pub metrics: MetricsConfig,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            version: SCENARIO_VERSION,
            name: "custom".into(),
            description: String::new(),
            plant: RobotParams::default(),
            nominal_mismatch: ParamMismatch::default(),
            input_map: InputMap::Paper,
            reference: ReferenceConfig::default(),
            initial: InitialConditions {
                position_m: [0.5, 0.0],
                ..InitialConditions::default()
            },
            observer: ObserverConfig::default(),
            controller: ControllerConfig::default(),
            noise: NoiseConfig::default(),
            dt_secs: 0.001,
            duration_secs: 20.0,
            max_tilt_rad: DEFAULT_MAX_TILT_RAD,
            metrics: MetricsConfig::default(),
        }
    }
}

/// An allowed interval, with open or closed ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub lo: f64,
    pub hi: f64,
    pub lo_open: bool,
    pub hi_open: bool,
}

impl Range {
    /// `[lo, hi]`
    pub const fn closed(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_open: false,
            hi_open: false,
        }
    }
    /// `(lo, hi]`
    pub const fn above(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_open: true,
            hi_open: false,
        }
    }
    /// `[lo, hi)`
    pub const fn below(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_open: false,
            hi_open: true,
        }
    }
    /// `(lo, hi)`
    pub const fn open(lo: f64, hi: f64) -> Self {
        Self {
            lo,
            hi,
            lo_open: true,
            hi_open: true,
        }
    }

    pub fn contains(&self, v: f64) -> bool {
        let lo_ok = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        let hi_ok = if self.hi_open {
            v < self.hi
        } else {
            v <= self.hi
        };
        lo_ok && hi_ok
    }
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (l, r) = (
            if self.lo_open { '(' } else { '[' },
            if self.hi_open { ')' } else { ']' },
        );
        write!(f, "a finite number in {l}{}, {}{r}", self.lo, self.hi)
    }
}

/// A numeric scenario field: its path and allowed range.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    pub path: String,
    pub range: Range,
}

fn invalid(field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> SimError {
    SimError::InvalidParameter {
        field: field.into(),
        value: value.to_string(),
        allowed: allowed.into(),
    }
}

use super::error::format_value;

const PI: f64 = std::f64::consts::PI;

impl Scenario {
    /// Every numeric field with its path and range. The same table drives validation, the
    /// panel's ranges and parameter sweeps.
    pub fn numeric_fields_mut(&mut self) -> Vec<(Field, &mut f64)> {
        let mut out = Vec::with_capacity(96);

        macro_rules! field {
            ($path:expr, $range:expr, $v:expr) => {
                out.push((
                    Field {
                        path: $path.to_string(),
                        range: $range,
                    },
                    $v,
                ))
            };
        }
        macro_rules! pair {
            ($path:expr, $range:expr, $v:expr) => {{
                let [a, b] = $v;
                field!(format!("{}[0]", $path), $range, a);
                field!(format!("{}[1]", $path), $range, b);
            }};
        }

        let Scenario {
            plant: p,
            nominal_mismatch: m,
            reference: r,
            initial: i,
            observer: o,
            controller: c,
            noise: n,
            metrics: me,
            dt_secs,
            duration_secs,
            max_tilt_rad,
            ..
        } = self;

        field!(
            "plant.shell_mass_kg",
            Range::above(0.0, 1000.0),
            &mut p.shell_mass_kg
        );
        field!(
            "plant.pendulum_mass_kg",
            Range::above(0.0, 1000.0),
            &mut p.pendulum_mass_kg
        );
        field!(
            "plant.shell_radius_m",
            Range::above(0.0, 10.0),
            &mut p.shell_radius_m
        );
        field!(
            "plant.pendulum_length_m",
            Range::above(0.0, 10.0),
            &mut p.pendulum_length_m
        );
        field!(
            "plant.gravity_mps2",
            Range::above(0.0, 100.0),
            &mut p.gravity_mps2
        );

        let pct = Range::closed(-90.0, 200.0);
        field!(
            "nominal_mismatch.shell_mass_pct",
            pct,
            &mut m.shell_mass_pct
        );
        field!(
            "nominal_mismatch.pendulum_mass_pct",
            pct,
            &mut m.pendulum_mass_pct
        );
        field!(
            "nominal_mismatch.shell_radius_pct",
            pct,
            &mut m.shell_radius_pct
        );
        field!(
            "nominal_mismatch.pendulum_length_pct",
            pct,
            &mut m.pendulum_length_pct
        );

        field!("reference.size_m", Range::above(0.0, 100.0), &mut r.size_m);
        field!(
            "reference.angular_rate_radps",
            Range::above(0.0, 10.0),
            &mut r.angular_rate_radps
        );
        field!(
            "reference.line_speed_mps",
            Range::closed(0.0, 10.0),
            &mut r.line_speed_mps
        );
        field!(
            "reference.line_heading_rad",
            Range::closed(-2.0 * PI, 2.0 * PI),
            &mut r.line_heading_rad
        );
        field!(
            "reference.soft_start_secs",
            Range::closed(0.1, 60.0),
            &mut r.soft_start_secs
        );
        field!(
            "reference.governor.accel_share",
            Range::above(0.0, 1.0),
            &mut r.governor.accel_share
        );
        field!(
            "reference.governor.lag_m",
            Range::above(0.0, 100.0),
            &mut r.governor.lag_m
        );
        field!(
            "reference.governor.bandwidth_radps",
            Range::above(0.0, 100.0),
            &mut r.governor.bandwidth_radps
        );

        pair!(
            "initial.position_m",
            Range::closed(-100.0, 100.0),
            &mut i.position_m
        );
        pair!(
            "initial.velocity_mps",
            Range::closed(-10.0, 10.0),
            &mut i.velocity_mps
        );
        pair!("initial.tilt_rad", Range::open(-PI, PI), &mut i.tilt_rad);
        pair!(
            "initial.tilt_rate_radps",
            Range::closed(-50.0, 50.0),
            &mut i.tilt_rate_radps
        );
        pair!(
            "initial.estimate_tilt_error_rad",
            Range::closed(-PI, PI),
            &mut i.estimate_tilt_error_rad
        );
        pair!(
            "initial.estimate_tilt_rate_error_radps",
            Range::closed(-50.0, 50.0),
            &mut i.estimate_tilt_rate_error_radps
        );
        pair!(
            "initial.estimate_position_error_m",
            Range::closed(-10.0, 10.0),
            &mut i.estimate_position_error_m
        );

        for (a, poles) in o.poles.iter_mut().enumerate() {
            field!(
                format!("observer.poles[{a}].theta"),
                Range::below(-500.0, 0.0),
                &mut poles.theta
            );
            for (j, [re, im]) in poles.rate.iter_mut().map(|p| p.each_mut()).enumerate() {
                field!(
                    format!("observer.poles[{a}].rate[{j}][0]"),
                    Range::below(-500.0, 0.0),
                    re
                );
                field!(
                    format!("observer.poles[{a}].rate[{j}][1]"),
                    Range::closed(-500.0, 500.0),
                    im
                );
            }
        }
        field!(
            "observer.rbf.width",
            Range::above(0.0, 10.0),
            &mut o.rbf.width
        );
        field!(
            "observer.rbf.learning_rate",
            Range::closed(0.0, 1e4),
            &mut o.rbf.learning_rate
        );
        field!(
            "observer.rbf.sigma",
            Range::closed(0.0, 100.0),
            &mut o.rbf.sigma
        );
        field!(
            "observer.rbf.filter_pole_radps",
            Range::above(0.0, 100.0),
            &mut o.rbf.filter_pole_radps
        );

        pair!(
            "controller.smc.lambda",
            Range::above(0.0, 1000.0),
            &mut c.smc.lambda
        );
        pair!(
            "controller.smc.gamma",
            Range::closed(0.0, 1000.0),
            &mut c.smc.gamma
        );
        pair!("controller.smc.k", Range::closed(0.0, 100.0), &mut c.smc.k);
        let [za, zb, zc] = &mut c.smc.zeta.custom;
        field!(
            "controller.smc.zeta.custom[0]",
            Range::closed(-100.0, 100.0),
            za
        );
        field!(
            "controller.smc.zeta.custom[1]",
            Range::closed(-100.0, 100.0),
            zb
        );
        field!(
            "controller.smc.zeta.custom[2]",
            Range::closed(-100.0, 100.0),
            zc
        );
        field!(
            "controller.smc.boundary_layer",
            Range::above(0.0, 100.0),
            &mut c.smc.boundary_layer
        );
        let cascade = &mut c.cascade;
        pair!(
            "controller.cascade.lambda",
            Range::above(0.0, 1000.0),
            &mut cascade.lambda
        );
        pair!(
            "controller.cascade.gamma",
            Range::closed(0.0, 1000.0),
            &mut cascade.gamma
        );
        pair!(
            "controller.cascade.k",
            Range::closed(0.0, 100.0),
            &mut cascade.k
        );
        field!(
            "controller.cascade.boundary_layer",
            Range::above(0.0, 100.0),
            &mut cascade.boundary_layer
        );
        field!(
            "controller.cascade.tilt_lambda",
            Range::above(0.0, 1000.0),
            &mut cascade.tilt_lambda
        );
        field!(
            "controller.cascade.tilt_gamma",
            Range::closed(0.0, 1000.0),
            &mut cascade.tilt_gamma
        );
        field!(
            "controller.cascade.tilt_k",
            Range::closed(0.0, 1000.0),
            &mut cascade.tilt_k
        );
        field!(
            "controller.cascade.tilt_boundary_layer",
            Range::above(0.0, 100.0),
            &mut cascade.tilt_boundary_layer
        );
        pair!("controller.fl.kp", Range::closed(0.0, 1e4), &mut c.fl.kp);
        pair!("controller.fl.kd", Range::closed(0.0, 1e3), &mut c.fl.kd);
        field!(
            "controller.torque_limit_nm",
            Range::above(0.0, 1000.0),
            &mut c.torque_limit_nm
        );
        field!(
            "controller.safety.j_min",
            Range::above(0.0, 100.0),
            &mut c.safety.j_min
        );
        field!(
            "controller.safety.accel_max_mps2",
            Range::above(0.0, 100.0),
            &mut c.safety.accel_max_mps2
        );

        field!("noise.power", Range::closed(0.0, 10.0), &mut n.power);
        field!(
            "noise.sample_time_secs",
            Range::above(0.0, 10.0),
            &mut n.sample_time_secs
        );
        field!(
            "noise.filter_time_constant_secs",
            Range::above(0.0, 100.0),
            &mut n.filter_time_constant_secs
        );

        field!("dt_secs", Range::closed(1e-5, 0.01), dt_secs);
        field!("duration_secs", Range::above(0.0, 600.0), duration_secs);
        field!("max_tilt_rad", Range::open(0.0, PI / 2.0), max_tilt_rad);
        field!(
            "metrics.window_start_secs",
            Range::closed(0.0, 600.0),
            &mut me.window_start_secs
        );
        field!(
            "metrics.window_end_secs",
            Range::above(0.0, 600.0),
            &mut me.window_end_secs
        );
        field!(
            "metrics.settle_threshold_m",
            Range::above(0.0, 10.0),
            &mut me.settle_threshold_m
        );
        out
    }

    /// The numeric field at `path` (e.g. `controller.cascade.lambda[0]`), from the same table.
    pub fn field_mut(&mut self, path: &str) -> Option<&mut f64> {
        self.numeric_fields_mut()
            .into_iter()
            .find(|(f, _)| f.path == path)
            .map(|(_, v)| v)
    }

    /// The numeric fields with their current values.
    pub fn numeric_fields(&self) -> Vec<(Field, f64)> {
        let mut copy = self.clone();
        copy.numeric_fields_mut()
            .into_iter()
            .map(|(f, v)| (f, *v))
            .collect()
    }

    /// Checks every field and the rules that tie fields together. The error names the
    /// field, its value and what is allowed.
    pub fn validate(&self) -> Result<(), SimError> {
        if self.version != SCENARIO_VERSION {
            return Err(SimError::UnsupportedVersion {
                found: self.version,
                supported: SCENARIO_VERSION,
            });
        }
        if self.name.chars().count() > 80 {
            return Err(invalid(
                "name",
                format!("{} characters", self.name.chars().count()),
                "at most 80 characters",
            ));
        }
        if self.description.chars().count() > 2000 {
            return Err(invalid(
                "description",
                format!("{} characters", self.description.chars().count()),
                "at most 2000 characters",
            ));
        }
        for (field, value) in self.numeric_fields() {
            if !(value.is_finite() && field.range.contains(value)) {
                return Err(invalid(
                    field.path,
                    format_value(value),
                    field.range.to_string(),
                ));
            }
        }
        let p = &self.plant;
        if p.pendulum_length_m >= p.shell_radius_m {
            return Err(invalid(
                "plant.pendulum_length_m",
                p.pendulum_length_m,
                format!(
                    "less than the shell radius {} m (the pendulum is inside the shell)",
                    p.shell_radius_m
                ),
            ));
        }
        let nominal = p.scaled(&self.nominal_mismatch);
        if nominal.pendulum_length_m >= nominal.shell_radius_m {
            return Err(invalid(
                "nominal_mismatch.pendulum_length_pct",
                self.nominal_mismatch.pendulum_length_pct,
                "a mismatch that keeps the nominal pendulum inside the nominal shell",
            ));
        }
        let rbf = &self.observer.rbf;
        if !(1..=64).contains(&rbf.nodes) {
            return Err(invalid(
                "observer.rbf.nodes",
                rbf.nodes,
                "an integer in [1, 64]",
            ));
        }
        for (a, poles) in self.observer.poles.iter().enumerate() {
            if let Some(problem) = poles.conjugate_problem() {
                return Err(invalid(
                    format!("observer.poles[{a}].rate"),
                    format!("{:?}", poles.rate),
                    problem,
                ));
            }
            for (k, pole) in poles.all().iter().enumerate() {
                if pole.norm() * self.dt_secs > MAX_POLE_STEP {
                    let path = match k {
                        0 => format!("observer.poles[{a}].theta"),
                        _ => format!("observer.poles[{a}].rate[{}]", k - 1),
                    };
                    return Err(invalid(
                        path,
                        format!("{pole}"),
                        format!(
                            "|p| ≤ {} / dt = {} 1/s",
                            MAX_POLE_STEP,
                            MAX_POLE_STEP / self.dt_secs
                        ),
                    ));
                }
            }
        }
        let zeta = &self.controller.smc.zeta;
        if zeta.choice == ZetaChoice::Custom {
            let [a, b, c] = zeta.custom;
            if !(a > 0.0 && a * c - b * b > 0.0) {
                return Err(invalid(
                    "controller.smc.zeta.custom",
                    format!("{:?}", zeta.custom),
                    "a positive definite [[a, b], [b, c]]: a > 0 and a·c − b² > 0",
                ));
            }
        }
        let steps = self.duration_secs / self.dt_secs;
        if steps > MAX_STEPS {
            return Err(invalid(
                "duration_secs",
                self.duration_secs,
                format!("at most {MAX_STEPS} steps of dt = {} s", self.dt_secs),
            ));
        }
        if self.noise.sample_time_secs < self.dt_secs {
            return Err(invalid(
                "noise.sample_time_secs",
                self.noise.sample_time_secs,
                format!("at least dt = {} s", self.dt_secs),
            ));
        }
        if self.controller.kind == ControllerKind::TiltCascade || self.reference.governor.enabled {
            // Both invert the held acceleration up to the tilt limit.
            check_tilt_limit(
                &Model::new(self.nominal_params(), self.input_map),
                self.max_tilt_rad,
                "nominal",
            )?;
        }
        let me = &self.metrics;
        if me.window_start_secs >= me.window_end_secs {
            return Err(invalid(
                "metrics.window_start_secs",
                me.window_start_secs,
                format!("less than metrics.window_end_secs = {}", me.window_end_secs),
            ));
        }
        Ok(())
    }

    /// Parses and validates a scenario from JSON ([`super::document::parse`]): one object
    /// with a `version`, nothing after it. Unknown fields, wrong types and values out of
    /// range are errors naming the field.
    pub fn from_json(text: &str) -> Result<Self, SimError> {
        let scenario: Scenario = super::document::parse(text, "scenario", MAX_SCENARIO_BYTES)?;
        scenario.validate()?;
        Ok(scenario)
    }

    pub fn to_json(&self) -> String {
        // A scenario holds only plain data: serialization cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Sets the duration, s, and stretches the metrics window's end to it when it is longer
    /// (never past 600 s), as `sphere-lab run --duration` does. Not validated here.
    pub fn set_duration(&mut self, duration_secs: f64) {
        self.duration_secs = duration_secs;
        self.metrics.window_end_secs = self.metrics.window_end_secs.max(duration_secs.min(600.0));
    }

    /// The nominal parameters the observer and controller believe.
    pub fn nominal_params(&self) -> RobotParams {
        self.plant.scaled(&self.nominal_mismatch)
    }
}
