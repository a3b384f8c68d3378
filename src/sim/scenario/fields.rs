//! The field table: every numeric field of a scenario with its path, range, unit and meaning,
//! and the on/off switches. The same table drives validation, the panel, links and batch
//! parameters.

use super::{InitialConditions, Scenario};
use crate::control::ControllerConfig;
use crate::hardware::{MotorConfig, SamplingConfig};
use crate::observer::ObserverConfig;
use crate::params::{ParamMismatch, RobotParams};
use crate::reference::ReferenceConfig;
use crate::world::WorldConfig;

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
            "reference.drive.max_speed_mps",
            Range::above(0.0, 5.0),
            "m/s",
            "Drive mode: speed of the desired point at full stick",
            &mut r.drive.max_speed_mps,
        );
        self.field(
            "reference.drive.accel_share",
            Range::above(0.0, 1.0),
            "",
            "Drive mode: share of the capacity at the tilt limit the desired point may ask for, whatever the stick does",
            &mut r.drive.accel_share,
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
            Range::closed(1.0, 1e4),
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
}
