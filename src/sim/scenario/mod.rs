//! The scenario: one serializable, versioned description that fully determines a run. Its
//! numeric fields and their ranges are one table (`fields.rs`), its validation the rules of
//! `rules.rs`, and what an edit changed from a preset `changes.rs`.

mod changes;
mod fields;
mod rules;

pub use changes::{Change, changes};
pub use fields::{Field, Range};

use serde::{Deserialize, Serialize};

use super::control::ControllerConfig;
use super::error::SimError;
use super::hardware::{MotorConfig, SamplingConfig};
use super::noise::NoiseConfig;
use super::observer::ObserverConfig;
use super::params::{InputMap, ParamMismatch, RobotParams};
use super::reference::ReferenceConfig;
use super::world::WorldConfig;

/// The scenario format this build reads and writes.
pub const SCENARIO_VERSION: u32 = 1;
/// Most steps one run may take (history length); 600 s at 1 ms.
pub const MAX_STEPS: f64 = 600_000.0;
/// Largest scenario text accepted, bytes.
pub const MAX_SCENARIO_BYTES: usize = 256 * 1024;
/// Largest `|p| · dt` of an observer pole: RK4 is accurate well inside its stability limit.
pub const MAX_POLE_STEP: f64 = 0.5;
/// Default tilt limit `δ_max`, rad: well below the horizontal.
pub const DEFAULT_MAX_TILT_RAD: f64 = 1.0;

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
    /// How the two torques act on shell and pendulum (eq. 16).
    pub input_map: InputMap,
    /// The reference path G_d(t) (eq. 61).
    pub reference: ReferenceConfig,
    /// The initial state of the plant and of the observer's estimate.
    pub initial: InitialConditions,
    /// The observer and its gains.
    pub observer: ObserverConfig,
    /// The control law, its gains, the torque limit and the safety layer.
    pub controller: ControllerConfig,
    /// Measurement noise on θ and φ (section 6).
    pub noise: NoiseConfig,
    /// Integration and sampling step, s. Paper: 0.001.
    pub dt_secs: f64,
    /// Simulated time, s.
    pub duration_secs: f64,
    /// Tilt limit `δ_max` of the pendulum, rad: the feasibility check, the speed governor and
    /// the tilt cascade keep within it. Default 1.
    pub max_tilt_rad: f64,
    /// The window and threshold of the metrics.
    pub metrics: MetricsConfig,
    /// The floor (slope, rolling resistance) and pushes; the paper's flat, lossless floor by
    /// default (eqs. W1–W4).
    pub world: WorldConfig,
    /// The motor's torque–speed line, current limit and lag (eqs. H1–H2); off by default.
    pub motor: MotorConfig,
    /// The digital controller's period, measurement delay and encoders; the paper's
    /// continuous, exact controller by default.
    pub sampling: SamplingConfig,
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
            world: WorldConfig::default(),
            motor: MotorConfig::default(),
            sampling: SamplingConfig::default(),
        }
    }
}

impl Scenario {
    /// Parses and validates a scenario from JSON ([`super::document::parse`]): one object
    /// with a `version`, nothing after it. Unknown fields, wrong types and values out of
    /// range are errors naming the field.
    pub fn from_json(text: &str) -> Result<Self, SimError> {
        let scenario: Scenario =
            super::document::parse(text, "scenario", MAX_SCENARIO_BYTES, &Self::shape())?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// The default scenario as a JSON value: the shape of every scenario document (which
    /// parts are objects, [`super::document::parse`]).
    pub fn shape() -> serde_json::Value {
        let mut s = Self::default();
        // One element of each list of objects, the shape of all its elements.
        s.world.pushes.push(Default::default());
        s.reference
            .drive
            .commands
            .push(super::reference::drive::DriveCommand {
                time_secs: 0.0,
                stick: [0.0; 2],
            });
        serde_json::to_value(s).unwrap_or_default()
    }

    /// The scenario as pretty-printed JSON, as [`Scenario::from_json`] reads it.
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

    /// The acceleration the desired point may ask for in drive mode, m/s²: the drive's share
    /// of the nominal robot's capacity at the tilt limit (the controller's model, like the
    /// speed governor's).
    pub fn drive_accel_limit_mps2(&self) -> f64 {
        let nominal = super::model::Model::new(self.nominal_params(), self.input_map);
        self.reference.drive.accel_share * super::capacity::capacity(&nominal, self.max_tilt_rad)
    }

    /// Drive mode's desired point at the start of the run ([`super::reference::drive`]).
    pub fn drive(&self) -> super::reference::drive::Drive {
        super::reference::drive::Drive::new(
            &self.reference.drive,
            self.drive_accel_limit_mps2(),
            self.initial.position_m.into(),
            self.initial.velocity_mps.into(),
        )
    }
}
