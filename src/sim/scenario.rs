//! The scenario: one serializable, versioned description that fully determines a run, and
//! its validation.

use serde::{Deserialize, Serialize};

use super::control::{ControllerConfig, ControllerKind, ZetaChoice};
use super::error::SimError;
use super::feasibility::{DEFAULT_MAX_TILT_RAD, check_tilt_limit};
use super::hardware::{ENCODER_COUNTS, MAX_DELAY_PERIODS, MotorConfig, SamplingConfig};
use super::model::Model;
use super::noise::NoiseConfig;
use super::observer::ObserverConfig;
use super::params::{InputMap, ParamMismatch, RobotParams};
use super::reference::ReferenceConfig;
use super::world::{MAX_PUSHES, WorldConfig};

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

/// An allowed interval, with open or closed ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
    /// The lower end itself is excluded.
    pub lo_open: bool,
    /// The upper end itself is excluded.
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

    /// Whether `v` lies in the interval (never for NaN).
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

/// A numeric scenario field: its path, allowed range, unit and meaning — the one source the
/// panel, validation, sweeps and `sphere-lab params` read.
#[derive(Clone, Debug, PartialEq)]
pub struct Field {
    /// Path in the scenario, e.g. `controller.smc.lambda[0]`.
    pub path: String,
    /// Values validation accepts.
    pub range: Range,
    /// Unit of the value ("" for a pure number), e.g. `rad/s`.
    pub unit: &'static str,
    /// What the field means, for tooltips and listings.
    pub doc: &'static str,
}

use super::error::format_value;

/// The rows of the field table, added section by section.
struct Table<'a>(Vec<(Field, &'a mut f64)>);

impl<'a> Table<'a> {
    /// One field.
    fn field(
        &mut self,
        path: impl Into<String>,
        range: Range,
        unit: &'static str,
        doc: &'static str,
        v: &'a mut f64,
    ) {
        let path = path.into();
        self.0.push((
            Field {
                path,
                range,
                unit,
                doc,
            },
            v,
        ));
    }

    /// The fields `path[0]` and `path[1]` of an axis pair.
    fn pair(
        &mut self,
        path: &str,
        range: Range,
        unit: &'static str,
        doc: &'static str,
        [x, y]: &'a mut [f64; 2],
    ) {
        self.field(format!("{path}[0]"), range, unit, doc, x);
        self.field(format!("{path}[1]"), range, unit, doc, y);
    }

    /// The plant and the nominal model's mismatch.
    fn plant_fields(&mut self, p: &'a mut RobotParams, m: &'a mut ParamMismatch) {
        self.field(
            "plant.shell_mass_kg",
            Range::above(0.0, 1000.0),
            "kg",
            "Shell mass M_s (section 6: 3 kg)",
            &mut p.shell_mass_kg,
        );
        self.field(
            "plant.pendulum_mass_kg",
            Range::above(0.0, 1000.0),
            "kg",
            "Pendulum mass M_p (section 6: 2 kg)",
            &mut p.pendulum_mass_kg,
        );
        self.field(
            "plant.shell_radius_m",
            Range::above(0.0, 10.0),
            "m",
            "Shell radius ρ (section 6: 0.2 m)",
            &mut p.shell_radius_m,
        );
        self.field(
            "plant.pendulum_length_m",
            Range::above(0.0, 10.0),
            "m",
            "Distance h from the shell centre to the pendulum's centre of mass, the l of section 6 (0.075 m); shorter than ρ",
            &mut p.pendulum_length_m
        );
        self.field(
            "plant.gravity_mps2",
            Range::above(0.0, 100.0),
            "m/s²",
            "Gravitational acceleration g (9.81 m/s²)",
            &mut p.gravity_mps2,
        );

        let pct = Range::closed(-90.0, 200.0);
        self.field(
            "nominal_mismatch.shell_mass_pct",
            pct,
            "%",
            "Nominal shell mass (what the observer and controller assume) relative to the plant",
            &mut m.shell_mass_pct,
        );
        self.field(
            "nominal_mismatch.pendulum_mass_pct",
            pct,
            "%",
            "Nominal pendulum mass relative to the plant",
            &mut m.pendulum_mass_pct,
        );
        self.field(
            "nominal_mismatch.shell_radius_pct",
            pct,
            "%",
            "Nominal shell radius relative to the plant",
            &mut m.shell_radius_pct,
        );
        self.field(
            "nominal_mismatch.pendulum_length_pct",
            pct,
            "%",
            "Nominal pendulum length relative to the plant",
            &mut m.pendulum_length_pct,
        );
    }

    /// The reference path and the speed governor.
    fn reference_fields(&mut self, r: &'a mut ReferenceConfig) {
        self.field(
            "reference.size_m",
            Range::above(0.0, 100.0),
            "m",
            "Radius / half-width of the path (eq. 61: A = 1)",
            &mut r.size_m,
        );
        self.field(
            "reference.angular_rate_radps",
            Range::above(0.0, 10.0),
            "rad/s",
            "Angular rate along the path (eq. 61: ω = 1)",
            &mut r.angular_rate_radps,
        );
        self.field(
            "reference.line_speed_mps",
            Range::closed(0.0, 10.0),
            "m/s",
            "Speed along the line",
            &mut r.line_speed_mps,
        );
        self.field(
            "reference.line_heading_rad",
            Range::closed(-2.0 * PI, 2.0 * PI),
            "rad",
            "Direction of the line from +X towards +Y",
            &mut r.line_heading_rad,
        );
        self.field(
            "reference.soft_start_secs",
            Range::closed(0.1, 60.0),
            "s",
            "Duration of the soft start",
            &mut r.soft_start_secs,
        );
        self.field(
            "reference.governor.accel_share",
            Range::above(0.0, 1.0),
            "",
            "Share of the capacity at the tilt limit the path may ask for; the rest is left to the feedback",
            &mut r.governor.accel_share
        );
        self.field(
            "reference.governor.lag_m",
            Range::above(0.0, 100.0),
            "m",
            "Distance between robot and desired point at which the governor halves the speed",
            &mut r.governor.lag_m,
        );
        self.field(
            "reference.governor.bandwidth_radps",
            Range::above(0.0, 100.0),
            "rad/s",
            "Bandwidth of the third-order filter that smooths the speed",
            &mut r.governor.bandwidth_radps,
        );
    }

    /// The floor and the pushes.
    fn world_fields(&mut self, w: &'a mut WorldConfig) {
        self.field(
            "world.slope_rad",
            Range::closed(0.0, 0.5),
            "rad",
            "Inclination σ of the floor (0: the paper's flat floor); the pendulum hangs along the true vertical",
            &mut w.slope_rad,
        );
        self.field(
            "world.downhill_heading_rad",
            Range::closed(-2.0 * PI, 2.0 * PI),
            "rad",
            "Direction the floor falls towards, from +X towards +Y",
            &mut w.downhill_heading_rad,
        );
        self.field(
            "world.rolling_coulomb",
            Range::closed(0.0, 0.5),
            "",
            "Rolling-resistance coefficient C_rr: force per normal load against the rolling (carpet ≈ 0.02–0.05)",
            &mut w.rolling_coulomb,
        );
        self.field(
            "world.rolling_viscous_nspm",
            Range::closed(0.0, 100.0),
            "N·s/m",
            "Viscous rolling resistance c_v: force per rolling speed",
            &mut w.rolling_viscous_nspm,
        );
        for (k, push) in w.pushes.iter_mut().enumerate() {
            self.field(
                format!("world.pushes[{k}].time_secs"),
                Range::closed(0.0, 600.0),
                "s",
                "When the push starts",
                &mut push.time_secs,
            );
            self.field(
                format!("world.pushes[{k}].heading_rad"),
                Range::closed(-2.0 * PI, 2.0 * PI),
                "rad",
                "Direction of the push, from +X towards +Y",
                &mut push.heading_rad,
            );
            self.field(
                format!("world.pushes[{k}].impulse_ns"),
                Range::closed(0.0, 100.0),
                "N·s",
                "Impulse of the push (force integrated over its duration)",
                &mut push.impulse_ns,
            );
            self.field(
                format!("world.pushes[{k}].duration_secs"),
                Range::closed(0.001, 5.0),
                "s",
                "Duration of the push (a smooth 1 − cos pulse)",
                &mut push.duration_secs,
            );
        }
    }

    /// The motor and the digital controller.
    fn hardware_fields(&mut self, m: &'a mut MotorConfig, s: &'a mut SamplingConfig) {
        self.field(
            "motor.stall_torque_nm",
            Range::above(0.0, 1000.0),
            "N·m",
            "Stall torque τ_s of the motor (eq. H1)",
            &mut m.stall_torque_nm,
        );
        self.field(
            "motor.no_load_speed_radps",
            Range::above(0.0, 1e4),
            "rad/s",
            "No-load speed ω₀ of the shell–pendulum joint, which turns at α̇ − 2θ̇ (eq. H1)",
            &mut m.no_load_speed_radps,
        );
        self.field(
            "motor.torque_limit_nm",
            Range::above(0.0, 1000.0),
            "N·m",
            "Current limit of the motor, as a torque (eq. H1)",
            &mut m.torque_limit_nm,
        );
        self.field(
            "motor.time_constant_secs",
            Range::closed(0.0, 1.0),
            "s",
            "Time constant T of the torque lag (eq. H2; 0: none)",
            &mut m.time_constant_secs,
        );
        self.field(
            "sampling.period_secs",
            Range::closed(0.0, 0.1),
            "s",
            "Controller period, a whole multiple of dt (0: at every integration step, as the paper)",
            &mut s.period_secs,
        );
    }

    /// The initial state of the plant and of the estimate.
    fn initial_fields(&mut self, i: &'a mut InitialConditions) {
        self.pair(
            "initial.position_m",
            Range::closed(-100.0, 100.0),
            "m",
            "Initial shell centre G(0) (eq. 61: (0.5, 0))",
            &mut i.position_m,
        );
        self.pair(
            "initial.velocity_mps",
            Range::closed(-10.0, 10.0),
            "m/s",
            "Initial velocity Ġ(0)",
            &mut i.velocity_mps,
        );
        self.pair(
            "initial.tilt_rad",
            Range::open(-PI, PI),
            "rad",
            "Initial pendulum tilt δ(0): δx = α − θ, δy = β − φ; 0 hangs down",
            &mut i.tilt_rad,
        );
        self.pair(
            "initial.tilt_rate_radps",
            Range::closed(-50.0, 50.0),
            "rad/s",
            "Initial tilt rate dδ/dt(0)",
            &mut i.tilt_rate_radps,
        );
        self.pair(
            "initial.estimate_tilt_error_rad",
            Range::closed(-PI, PI),
            "rad",
            "The observer's initial error in the tilts",
            &mut i.estimate_tilt_error_rad,
        );
        self.pair(
            "initial.estimate_tilt_rate_error_radps",
            Range::closed(-50.0, 50.0),
            "rad/s",
            "The observer's initial error in the tilt rates",
            &mut i.estimate_tilt_rate_error_radps,
        );
        self.pair(
            "initial.estimate_position_error_m",
            Range::closed(-10.0, 10.0),
            "m",
            "The observer's initial error in the position, Ĝ − G",
            &mut i.estimate_position_error_m,
        );
    }

    /// The observer poles and the RBF network.
    fn observer_fields(&mut self, o: &'a mut ObserverConfig) {
        for (a, poles) in o.poles.iter_mut().enumerate() {
            self.field(
                format!("observer.poles[{a}].theta"),
                Range::below(-500.0, 0.0),
                "1/s",
                "Observer pole of the shell-angle correction (real; slow filters position noise)",
                &mut poles.theta,
            );
            for (j, [re, im]) in poles.rate.iter_mut().map(|p| p.each_mut()).enumerate() {
                self.field(
                    format!("observer.poles[{a}].rate[{j}][0]"),
                    Range::below(-500.0, 0.0),
                    "1/s",
                    "Real part of an observer pole on the shell rate for (shell rate, δ, dδ/dt)",
                    re,
                );
                self.field(
                    format!("observer.poles[{a}].rate[{j}][1]"),
                    Range::closed(-500.0, 500.0),
                    "1/s",
                    "Imaginary part; complex poles come as a conjugate pair",
                    im,
                );
            }
        }
        self.field(
            "observer.rbf.width",
            Range::above(0.0, 10.0),
            "",
            "Gaussian width η of the RBF network, in normalized inputs",
            &mut o.rbf.width,
        );
        self.field(
            "observer.rbf.learning_rate",
            Range::closed(0.0, 1e4),
            "",
            "Adaptation gain γ of the RBF weights (eq. 33)",
            &mut o.rbf.learning_rate,
        );
        self.field(
            "observer.rbf.sigma",
            Range::closed(0.0, 100.0),
            "",
            "σ-modification: leakage that keeps the RBF weights bounded (0 = as printed)",
            &mut o.rbf.sigma,
        );
        self.field(
            "observer.rbf.filter_pole_radps",
            Range::above(0.0, 100.0),
            "rad/s",
            "Pole p of the observer's input filter (eq. 64: 2)",
            &mut o.rbf.filter_pole_radps,
        );
    }

    /// The control laws' gains, the torque limit and the safety layer.
    fn controller_fields(&mut self, c: &'a mut ControllerConfig) {
        self.pair(
            "controller.smc.lambda",
            Range::above(0.0, 1000.0),
            "1/s",
            "Sliding surface slope λ, S = ė + λe (eq. 46; paper: 50)",
            &mut c.smc.lambda,
        );
        self.pair(
            "controller.smc.gamma",
            Range::closed(0.0, 1000.0),
            "1/s",
            "Reaching gain γ (eq. 48; paper: 40, 4)",
            &mut c.smc.gamma,
        );
        self.pair(
            "controller.smc.k",
            Range::closed(0.0, 100.0),
            "m/s²",
            "Switching gain k (eq. 50; paper: 0.1)",
            &mut c.smc.k,
        );
        let [za, zb, zc] = &mut c.smc.zeta.custom;
        self.field(
            "controller.smc.zeta.custom[0]",
            Range::closed(-100.0, 100.0),
            "",
            "ζ = [[a, b], [b, c]], positive definite: a",
            za,
        );
        self.field(
            "controller.smc.zeta.custom[1]",
            Range::closed(-100.0, 100.0),
            "",
            "ζ = [[a, b], [b, c]], positive definite: b",
            zb,
        );
        self.field(
            "controller.smc.zeta.custom[2]",
            Range::closed(-100.0, 100.0),
            "",
            "ζ = [[a, b], [b, c]], positive definite: c",
            zc,
        );
        self.field(
            "controller.smc.boundary_layer",
            Range::above(0.0, 100.0),
            "m/s",
            "Boundary layer ε of tanh(S/ε), replacing sgn(S) of eq. 50; the paper gives none (1 = plain tanh)",
            &mut c.smc.boundary_layer
        );
        let cascade = &mut c.cascade;
        self.pair(
            "controller.cascade.lambda",
            Range::above(0.0, 1000.0),
            "1/s",
            "Outer sliding surface slope λ, S = ė + λe (eq. 46)",
            &mut cascade.lambda,
        );
        self.pair(
            "controller.cascade.gamma",
            Range::closed(0.0, 1000.0),
            "1/s",
            "Outer reaching gain γ (eq. 48)",
            &mut cascade.gamma,
        );
        self.pair(
            "controller.cascade.k",
            Range::closed(0.0, 100.0),
            "m/s²",
            "Outer switching gain k (eq. 50)",
            &mut cascade.k,
        );
        self.field(
            "controller.cascade.boundary_layer",
            Range::above(0.0, 100.0),
            "m/s",
            "Boundary layer ε of the outer tanh(S/ε)",
            &mut cascade.boundary_layer,
        );
        self.field(
            "controller.cascade.tilt_lambda",
            Range::above(0.0, 1000.0),
            "1/s",
            "Tilt sliding surface slope λ_δ",
            &mut cascade.tilt_lambda,
        );
        self.field(
            "controller.cascade.tilt_gamma",
            Range::closed(0.0, 1000.0),
            "1/s",
            "Tilt reaching gain γ_δ",
            &mut cascade.tilt_gamma,
        );
        self.field(
            "controller.cascade.tilt_k",
            Range::closed(0.0, 1000.0),
            "rad/s²",
            "Tilt switching gain k_δ",
            &mut cascade.tilt_k,
        );
        self.field(
            "controller.cascade.tilt_boundary_layer",
            Range::above(0.0, 100.0),
            "rad/s",
            "Boundary layer ε_δ of the tilt switching term",
            &mut cascade.tilt_boundary_layer,
        );
        self.pair(
            "controller.fl.kp",
            Range::closed(0.0, 1e4),
            "1/s²",
            "Position gain K_p of the feedback linearization (the paper gives none)",
            &mut c.fl.kp,
        );
        self.pair(
            "controller.fl.kd",
            Range::closed(0.0, 1e3),
            "1/s",
            "Velocity gain K_d of the feedback linearization (the paper gives none)",
            &mut c.fl.kd,
        );
        self.field(
            "controller.torque_limit_nm",
            Range::above(0.0, 1000.0),
            "N·m",
            "Saturation of each torque (section 6: 10 N·m)",
            &mut c.torque_limit_nm,
        );
        self.field(
            "controller.safety.j_min",
            Range::above(0.0, 100.0),
            "m/s²/N·m",
            "J guard threshold (also the 'J near zero' event)",
            &mut c.safety.j_min,
        );
        self.field(
            "controller.safety.accel_max_mps2",
            Range::above(0.0, 100.0),
            "m/s²",
            "Largest demanded acceleration per axis (acceleration clip)",
            &mut c.safety.accel_max_mps2,
        );
    }
}

/// `text` (the field `field`) has at most `max` characters.
fn check_length(field: &str, text: &str, max: usize) -> Result<(), SimError> {
    let n = text.chars().count();
    if n > max {
        return Err(SimError::invalid(
            field,
            format!("{n} characters"),
            format!("at most {max} characters"),
        ));
    }
    Ok(())
}

const PI: f64 = std::f64::consts::PI;

impl Scenario {
    /// Every numeric field with its path and range. The same table drives validation, the
    /// panel's ranges and parameter sweeps.
    pub fn numeric_fields_mut(&mut self) -> Vec<(Field, &mut f64)> {
        let Scenario {
            plant,
            nominal_mismatch,
            reference,
            initial,
            observer,
            controller,
            noise: n,
            metrics: me,
            dt_secs,
            duration_secs,
            max_tilt_rad,
            world,
            motor,
            sampling,
            ..
        } = self;
        let mut t = Table(Vec::with_capacity(96));
        t.plant_fields(plant, nominal_mismatch);
        t.world_fields(world);
        t.hardware_fields(motor, sampling);
        t.reference_fields(reference);
        t.initial_fields(initial);
        t.observer_fields(observer);
        t.controller_fields(controller);
        t.field(
            "noise.power",
            Range::closed(0.0, 10.0),
            "rad²·s",
            "Power of the measurement noise (paper: 0.01)",
            &mut n.power,
        );
        t.field(
            "noise.sample_time_secs",
            Range::above(0.0, 10.0),
            "s",
            "Hold time of each noise sample (paper: 0.1)",
            &mut n.sample_time_secs,
        );
        t.field(
            "noise.filter_time_constant_secs",
            Range::above(0.0, 100.0),
            "s",
            "Time constant τ of the noise filter 1/(τs + 1) (paper: 2)",
            &mut n.filter_time_constant_secs,
        );

        t.field(
            "dt_secs",
            Range::closed(1e-5, 0.01),
            "s",
            "Integration and sampling step; the paper samples at 1 ms (restarts the run)",
            dt_secs,
        );
        t.field(
            "duration_secs",
            Range::above(0.0, 600.0),
            "s",
            "Simulated time (restarts the run)",
            duration_secs,
        );
        t.field(
            "max_tilt_rad",
            Range::open(0.0, PI / 2.0),
            "rad",
            "Largest pendulum tilt δ_max the robot may use: the feasibility check, the speed governor and the tilt cascade keep within it",
            max_tilt_rad
        );
        t.field(
            "metrics.window_start_secs",
            Range::closed(0.0, 600.0),
            "s",
            "Start of the RMS / max window",
            &mut me.window_start_secs,
        );
        t.field(
            "metrics.window_end_secs",
            Range::above(0.0, 600.0),
            "s",
            "End of the RMS / max window",
            &mut me.window_end_secs,
        );
        t.field(
            "metrics.settle_threshold_m",
            Range::above(0.0, 10.0),
            "m",
            "Settling threshold on the path error",
            &mut me.settle_threshold_m,
        );
        t.0
    }

    /// Every on/off switch with its path and meaning: the panel's checkboxes read them here.
    pub fn switches_mut(&mut self) -> [(&'static str, &'static str, &mut bool); 8] {
        let Scenario {
            reference: r,
            observer: o,
            controller: c,
            noise: n,
            motor,
            ..
        } = self;
        [
            (
                "reference.soft_start",
                "Begin at the robot's position and velocity and blend into the path (degree-7, continuous up to jerk)",
                &mut r.soft_start,
            ),
            (
                "reference.governor.enabled",
                "Advance the desired point along the path by a progress variable, slower where the path would ask for more acceleration than the robot holds or when the robot falls behind (continuous up to jerk)",
                &mut r.governor.enabled,
            ),
            (
                "controller.safety.j_guard",
                "Keep |J_ii| ≥ j_min with its sign at rest, instead of dividing by a J near zero",
                &mut c.safety.j_guard,
            ),
            (
                "controller.safety.accel_clip",
                "Clip the demanded acceleration d²G/dt² per axis",
                &mut c.safety.accel_clip,
            ),
            (
                "observer.rbf.enabled",
                "Learn the residual the nominal model misses (eqs. 31–33)",
                &mut o.rbf.enabled,
            ),
            (
                "observer.rbf.filter",
                "Filter the basis by 1/(s + p) before adapting (eq. 64: p = 2)",
                &mut o.rbf.filter,
            ),
            (
                "noise.enabled",
                "Band-limited white noise on the measured θ and φ (section 6)",
                &mut n.enabled,
            ),
            (
                "motor.enabled",
                "Model the motor between shell and pendulum: its torque–speed line, current limit and lag (eqs. H1–H2; motor map only)",
                &mut motor.enabled,
            ),
        ]
    }

    /// The switch at `path`: its meaning and value.
    pub fn switch(&self, path: &str) -> Option<(&'static str, bool)> {
        self.clone()
            .switches_mut()
            .into_iter()
            .find(|(p, _, _)| *p == path)
            .map(|(_, doc, v)| (doc, *v))
    }

    /// The switch at `path`, to set.
    pub fn switch_mut(&mut self, path: &str) -> Option<&mut bool> {
        self.switches_mut()
            .into_iter()
            .find(|(p, _, _)| *p == path)
            .map(|(_, _, v)| v)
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
                document: "scenario",
                found: self.version,
                supported: SCENARIO_VERSION,
            });
        }
        check_length("name", &self.name, 80)?;
        check_length("description", &self.description, 2000)?;
        for (field, value) in self.numeric_fields() {
            if !(value.is_finite() && field.range.contains(value)) {
                return Err(SimError::invalid(
                    field.path,
                    format_value(value),
                    field.range.to_string(),
                ));
            }
        }
        // The rules that tie fields together, in the order they are reported.
        type Rule = fn(&Scenario) -> Result<(), SimError>;
        let rules: [Rule; 13] = [
            Self::check_pendulum_inside,
            Self::check_nominal_pendulum_inside,
            Self::check_rbf_nodes,
            Self::check_observer_poles,
            Self::check_zeta,
            Self::check_step_count,
            Self::check_noise_sample_time,
            Self::check_held_tilt,
            Self::check_metrics_window,
            Self::check_push_count,
            Self::check_slope_held,
            Self::check_motor_map,
            Self::check_sampling,
        ];
        rules.iter().try_for_each(|rule| rule(self))
    }

    /// The pendulum lies inside the shell: h < ρ.
    fn check_pendulum_inside(&self) -> Result<(), SimError> {
        let p = &self.plant;
        if p.pendulum_length_m >= p.shell_radius_m {
            return Err(SimError::invalid(
                "plant.pendulum_length_m",
                p.pendulum_length_m,
                format!(
                    "less than the shell radius {} m (the pendulum is inside the shell)",
                    p.shell_radius_m
                ),
            ));
        }
        Ok(())
    }

    /// So does the nominal model's.
    fn check_nominal_pendulum_inside(&self) -> Result<(), SimError> {
        let nominal = self.nominal_params();
        if nominal.pendulum_length_m >= nominal.shell_radius_m {
            return Err(SimError::invalid(
                "nominal_mismatch.pendulum_length_pct",
                self.nominal_mismatch.pendulum_length_pct,
                "a mismatch that keeps the nominal pendulum inside the nominal shell",
            ));
        }
        Ok(())
    }

    /// 1–64 RBF nodes per axis.
    fn check_rbf_nodes(&self) -> Result<(), SimError> {
        let nodes = self.observer.rbf.nodes;
        if !(1..=64).contains(&nodes) {
            return Err(SimError::invalid(
                "observer.rbf.nodes",
                nodes,
                "an integer in [1, 64]",
            ));
        }
        Ok(())
    }

    /// Complex observer poles come in conjugate pairs, and none is too fast for dt.
    fn check_observer_poles(&self) -> Result<(), SimError> {
        for (a, poles) in self.observer.poles.iter().enumerate() {
            if let Some(problem) = poles.conjugate_problem() {
                return Err(SimError::invalid(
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
                    return Err(SimError::invalid(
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
        Ok(())
    }

    /// A custom ζ is symmetric positive definite.
    fn check_zeta(&self) -> Result<(), SimError> {
        let zeta = &self.controller.smc.zeta;
        let [a, b, c] = zeta.custom;
        if zeta.choice == ZetaChoice::Custom && !(a > 0.0 && a * c - b * b > 0.0) {
            return Err(SimError::invalid(
                "controller.smc.zeta.custom",
                format!("{:?}", zeta.custom),
                "a positive definite [[a, b], [b, c]]: a > 0 and a·c − b² > 0",
            ));
        }
        Ok(())
    }

    /// At most [`MAX_STEPS`] steps.
    fn check_step_count(&self) -> Result<(), SimError> {
        if self.duration_secs / self.dt_secs > MAX_STEPS {
            return Err(SimError::invalid(
                "duration_secs",
                self.duration_secs,
                format!("at most {MAX_STEPS} steps of dt = {} s", self.dt_secs),
            ));
        }
        Ok(())
    }

    /// A noise sample lasts at least one step.
    fn check_noise_sample_time(&self) -> Result<(), SimError> {
        if self.noise.sample_time_secs < self.dt_secs {
            return Err(SimError::invalid(
                "noise.sample_time_secs",
                self.noise.sample_time_secs,
                format!("at least dt = {} s", self.dt_secs),
            ));
        }
        Ok(())
    }

    /// The tilt cascade and the speed governor both invert the held acceleration up to the
    /// tilt limit: it must grow all the way there.
    fn check_held_tilt(&self) -> Result<(), SimError> {
        if self.controller.kind == ControllerKind::TiltCascade || self.reference.governor.enabled {
            check_tilt_limit(
                &Model::new(self.nominal_params(), self.input_map),
                self.max_tilt_rad,
                "nominal",
            )?;
        }
        Ok(())
    }

    /// At most [`MAX_PUSHES`] pushes.
    fn check_push_count(&self) -> Result<(), SimError> {
        let n = self.world.pushes.len();
        if n > MAX_PUSHES {
            return Err(SimError::invalid(
                "world.pushes",
                format!("{n} pushes"),
                format!("at most {MAX_PUSHES} pushes"),
            ));
        }
        Ok(())
    }

    /// The robot can stand on the slope with its pendulum within the tilt limit.
    fn check_slope_held(&self) -> Result<(), SimError> {
        if self.world.slope_rad == 0.0 {
            return Ok(());
        }
        let model = Model::new(self.plant, self.input_map);
        let steepest = super::feasibility::steepest_held_slope(&model, self.max_tilt_rad);
        if self.world.slope_rad >= steepest {
            return Err(SimError::invalid(
                "world.slope_rad",
                self.world.slope_rad,
                format!(
                    "less than {} rad: the steepest slope this robot stands on with its pendulum \
                     within max_tilt_rad = {} rad",
                    format_value(steepest),
                    format_value(self.max_tilt_rad)
                ),
            ));
        }
        Ok(())
    }

    /// The motor model is the motor map's.
    fn check_motor_map(&self) -> Result<(), SimError> {
        if self.motor.enabled && self.input_map != InputMap::Motor {
            return Err(SimError::invalid(
                "motor.enabled",
                true,
                "only with input_map = \"motor\": the paper's map [τ, τ] has no axle whose \
                 speed limits the torque",
            ));
        }
        Ok(())
    }

    /// The controller period is a whole multiple of the step; delay and encoders in range.
    fn check_sampling(&self) -> Result<(), SimError> {
        let s = &self.sampling;
        if s.period_steps(self.dt_secs).is_none() {
            return Err(SimError::invalid(
                "sampling.period_secs",
                format_value(s.period_secs),
                format!(
                    "0 or a whole multiple of dt_secs = {} s",
                    format_value(self.dt_secs)
                ),
            ));
        }
        if s.delay_periods > MAX_DELAY_PERIODS {
            return Err(SimError::invalid(
                "sampling.delay_periods",
                s.delay_periods,
                format!("a whole number of periods in [0, {MAX_DELAY_PERIODS}]"),
            ));
        }
        if s.encoder_counts != 0 && !ENCODER_COUNTS.contains(&s.encoder_counts) {
            return Err(SimError::invalid(
                "sampling.encoder_counts",
                s.encoder_counts,
                format!(
                    "0 (exact) or a whole number of counts per revolution in [{}, {}]",
                    ENCODER_COUNTS.start(),
                    ENCODER_COUNTS.end()
                ),
            ));
        }
        Ok(())
    }

    /// The metrics window is not empty.
    fn check_metrics_window(&self) -> Result<(), SimError> {
        let me = &self.metrics;
        if me.window_start_secs >= me.window_end_secs {
            return Err(SimError::invalid(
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
        let scenario: Scenario =
            super::document::parse(text, "scenario", MAX_SCENARIO_BYTES, &Self::shape())?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// The default scenario as a JSON value: the shape of every scenario document (which
    /// parts are objects, [`super::document::parse`]).
    pub fn shape() -> serde_json::Value {
        serde_json::to_value(Self::default()).unwrap_or_default()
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
}

/// One field that differs between two scenarios: its path and both values, as text.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// The field's path, e.g. `controller.smc.k[0]` or `observer.kind`.
    pub path: String,
    /// Its value in the edited scenario.
    pub now: String,
    /// Its value in the scenario it came from.
    pub was: String,
}

/// The fields of `edited` that differ from `from`, in document order (name and description
/// aside): leaves of their JSON, and a whole array or object where one side lacks it.
pub fn changes(from: &Scenario, edited: &Scenario) -> Vec<Change> {
    use serde_json::Value;
    fn shown(v: &Value) -> String {
        match v {
            Value::Number(n) => n.as_f64().map_or_else(|| n.to_string(), format_value),
            Value::String(s) => s.clone(),
            other => {
                let text = other.to_string();
                match text.char_indices().nth(60) {
                    Some((end, _)) => format!("{}…", &text[..end]),
                    None => text,
                }
            }
        }
    }
    fn walk(path: &str, was: &Value, now: &Value, out: &mut Vec<Change>) {
        match (was, now) {
            (Value::Object(a), Value::Object(b)) => {
                for (key, value) in b {
                    let at = if path.is_empty() {
                        key.clone()
                    } else {
                        format!("{path}.{key}")
                    };
                    match a.get(key) {
                        Some(old) => walk(&at, old, value, out),
                        None => out.push(Change {
                            path: at,
                            now: shown(value),
                            was: "none".into(),
                        }),
                    }
                }
            }
            (Value::Array(a), Value::Array(b)) if a.len() == b.len() => {
                for (i, (old, value)) in a.iter().zip(b).enumerate() {
                    walk(&format!("{path}[{i}]"), old, value, out);
                }
            }
            _ if was != now => out.push(Change {
                path: path.to_string(),
                now: shown(now),
                was: shown(was),
            }),
            _ => {}
        }
    }
    let mut out = Vec::new();
    let value = |s: &Scenario| {
        let mut v = serde_json::to_value(s).unwrap_or_default();
        if let Some(fields) = v.as_object_mut() {
            fields.remove("name");
            fields.remove("description");
        }
        v
    };
    walk("", &value(from), &value(edited), &mut out);
    out
}
