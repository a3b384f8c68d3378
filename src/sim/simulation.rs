//! The closed loop: plant, measurement, observer, controller, saturation, sampled once per
//! step with the control held over it (as the paper samples at 1 ms), integrated with RK4.

use std::sync::OnceLock;

use nalgebra::Vector2;

use super::capacity;
use super::control::{self, ControlInput, Controller, ControllerConfig};
use super::error::SimError;
use super::feasibility::Feasibility;
use super::hardware::{Motor, Sampler};
use super::metrics::Metrics;
use super::model::{self, Axis, Model, State, Torque, rk4_step, rk4_step_from};
use super::noise::MeasurementNoise;
use super::observer::{
    ModelBasedObserver, Observer, ObserverKind, ObserverStep, PaperObserver, TrueStateObserver,
    measure, poles::AxisGain,
};
use super::path_distance::PathDistance;
use super::record::{EventKind, EventMonitor, StepFlags, StepRecord};
use super::reference::PathShape;
use super::reference::Reference;
use super::reference::drive::{Drive, DriveCommand, MAX_COMMANDS};
use super::reference::governor::Governor;
use super::scenario::Scenario;
use super::world::World;

/// Largest angle the state may reach before the run counts as diverged, rad.
const MAX_ANGLE_RAD: f64 = 1e6;
/// Largest rate, as a fraction of a radian per step: beyond it RK4 no longer resolves the
/// motion.
const MAX_RATE_RAD_PER_STEP: f64 = 1.0;

/// A run in progress. Create it with [`Simulation::new`], advance it with [`Simulation::step`].
pub struct Simulation {
    scenario: Scenario,
    plant: Model,
    nominal: Model,
    reference: Reference,
    noise: MeasurementNoise,
    observer: Box<dyn Observer>,
    controller: Box<dyn Controller>,
    j_at_rest: Vector2<f64>,
    /// The speed governor, when the reference has one.
    governor: Option<Governor>,
    /// The stick's desired point, in drive mode.
    drive: Option<Drive>,
    /// The nearest-point search over the path, for the distance to it.
    path_distance: PathDistance,
    /// The floor and pushes when they are not the paper's (eqs. W1–W4).
    world: Option<World>,
    /// The motor's limits and lag, when modelled (eqs. H1–H2).
    motor: Option<Motor>,
    /// The digital controller's readings, when it is not the paper's continuous one.
    sampler: Option<Sampler>,
    /// The controller's last output, held between the digital controller's periods.
    held: Option<control::ControlOutput>,
    /// Computed on first use: batch runs never need it.
    feasibility: OnceLock<Feasibility>,
    /// Computed on first use, like the feasibility.
    limitations: OnceLock<Vec<super::limitations::Limitation>>,
    x: State,
    /// The plant's accelerations at `x` on the paper's floor: the next step's first RK4
    /// stage, computed as soon as `x` is known so that it runs alongside the observer.
    plant_at_x: model::PairAccel,
    /// The measurement at the current instant (noise included).
    y: super::observer::Output,
    step: u64,
    total_steps: u64,
    history: Vec<StepRecord>,
    monitor: EventMonitor,
    failure: Option<SimError>,
}

/// The observer gains the scenario's poles give on the nominal model, per axis.
///
/// The tilt is observable from `θ̇` only through gravity's pull of the pendulum on the shell
/// (`a = ∂θ̈/∂δ ≠ 0`, `docs/errata.md` §5); when the nominal pendulum's weight is too small
/// for that, the error names the parameter that makes it so.
pub fn observer_gains(scenario: &Scenario) -> Result<[AxisGain; 2], SimError> {
    let nominal_params = scenario.nominal_params();
    let nominal = Model::new(nominal_params, scenario.input_map);
    let lin = nominal.linearize_at_rest();
    let mut gains = [None; 2];
    for (a, poles) in scenario.observer.poles.iter().enumerate() {
        gains[a] = AxisGain::place(&lin, poles);
    }
    if let [Some(x), Some(y)] = gains {
        return Ok([x, y]);
    }
    // The weight's pull on the shell, against the paper's robot: blame the smaller share.
    let paper = super::params::RobotParams::default();
    let mass_share = nominal_params.pendulum_mass_kg / paper.pendulum_mass_kg;
    let length_share = nominal_params.pendulum_length_m / paper.pendulum_length_m;
    let (field, value) = if mass_share <= length_share {
        ("plant.pendulum_mass_kg", scenario.plant.pendulum_mass_kg)
    } else {
        ("plant.pendulum_length_m", scenario.plant.pendulum_length_m)
    };
    Err(SimError::InvalidParameter {
        field: field.into(),
        value: super::error::format_value(value),
        allowed: format!(
            "a pendulum whose weight pulls on the shell enough for the observer to see the tilt \
             (the nominal model gives ∂θ̈/∂δ = {}, so the observer poles cannot be placed)",
            super::error::format_value(lin.a)
        ),
    })
}

impl Simulation {
    /// Validates the scenario and samples the initial instant.
    pub fn new(scenario: Scenario) -> Result<Self, SimError> {
        scenario.validate()?;
        let plant = Model::new(scenario.plant, scenario.input_map);
        let nominal = Model::new(scenario.nominal_params(), scenario.input_map);
        let init = &scenario.initial;
        let radius = plant.radius();
        let position = Vector2::from(init.position_m);
        let velocity = Vector2::from(init.velocity_mps);
        let x0 = model::state_from_motion(
            position,
            velocity,
            Vector2::from(init.tilt_rad),
            Vector2::from(init.tilt_rate_radps),
            radius,
        );
        let x_hat0 = model::state_from_motion(
            position + Vector2::from(init.estimate_position_error_m),
            velocity,
            Vector2::from(init.tilt_rad) + Vector2::from(init.estimate_tilt_error_rad),
            Vector2::from(init.tilt_rate_radps)
                + Vector2::from(init.estimate_tilt_rate_error_radps),
            nominal.radius(),
        );
        let observer: Box<dyn Observer> = match scenario.observer.kind {
            ObserverKind::TrueState => Box::new(TrueStateObserver::new(x0)),
            ObserverKind::PaperLiteral => {
                Box::new(PaperObserver::new(x_hat0, &scenario.observer.rbf))
            }
            ObserverKind::ModelBased => Box::new(ModelBasedObserver::new(
                nominal,
                x_hat0,
                observer_gains(&scenario)?,
                &scenario.observer.rbf,
            )),
        };
        let j_at_rest = nominal.output_dynamics(&State::zeros()).j;
        let total_steps = (scenario.duration_secs / scenario.dt_secs).round() as u64;
        let reference = Reference::new(scenario.reference.clone(), position, velocity);
        let governor = scenario.reference.governor.enabled.then(|| {
            let capacity = capacity::capacity(&nominal, scenario.max_tilt_rad);
            Governor::new(scenario.reference.governor, &reference, capacity)
        });
        let drive = (scenario.reference.shape == PathShape::Driven).then(|| scenario.drive());
        let mut sim = Self {
            drive,
            path_distance: PathDistance::new(&reference),
            world: World::new(&scenario.world, &scenario.plant),
            motor: Motor::new(&scenario.motor, scenario.input_map, scenario.dt_secs),
            sampler: Sampler::new(&scenario.sampling, scenario.dt_secs, measure(&x0)),
            held: None,
            reference,
            noise: MeasurementNoise::new(&scenario.noise, scenario.dt_secs),
            controller: control::build(&scenario.controller, &nominal, scenario.max_tilt_rad),
            observer,
            j_at_rest,
            governor,
            feasibility: OnceLock::new(),
            limitations: OnceLock::new(),
            plant_at_x: plant.pair_accel(&x0),
            plant,
            nominal,
            x: x0,
            y: measure(&x0),
            step: 0,
            total_steps,
            history: Vec::with_capacity(total_steps as usize + 1),
            monitor: EventMonitor::default(),
            failure: None,
            scenario,
        };
        sim.sample();
        Ok(sim)
    }

    /// The scenario this run simulates (validated).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The reference of this run (its soft start depends on the start state).
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// Current time, s.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.scenario.dt_secs
    }

    /// Every recorded step so far, `t = 0` first.
    pub fn records(&self) -> &[StepRecord] {
        &self.history
    }

    /// The events detected so far and their counts.
    pub fn monitor(&self) -> &EventMonitor {
        &self.monitor
    }

    /// The divergence that stopped the run, if any.
    pub fn failure(&self) -> Option<&SimError> {
        self.failure.as_ref()
    }

    /// The run reached its duration or diverged.
    pub fn is_done(&self) -> bool {
        self.failure.is_some() || self.step >= self.total_steps
    }

    /// The robot's capacity at the tilt limit against the reference's demand (computed on the
    /// first call, about a millisecond).
    pub fn feasibility(&self) -> &Feasibility {
        self.feasibility
            .get_or_init(|| Feasibility::of(&self.scenario))
    }

    /// What the controller's model misses at `record`'s instant: the plant's output
    /// acceleration `G̈` minus the nominal model's at the true state and the applied torque
    /// (the slope's pull, the rolling resistance, a push, a wrong robot), m/s². Computed from the
    /// record, at no cost to the run.
    pub fn unmodelled_accel(&self, record: &StepRecord) -> Vector2<f64> {
        let (x, u) = (&record.x, &record.torque);
        let push = self
            .world
            .as_ref()
            .map(|w| w.push_over(record.t_secs, self.scenario.dt_secs));
        Vector2::from(Axis::BOTH.map(|axis| {
            let i = axis.index();
            let plant = match (&self.world, push) {
                (Some(world), Some(push)) => {
                    let force = world.shell_forces(&self.plant, x, push)[i];
                    world.axis_accel(&self.plant, x, axis, force).at(u[i])[0]
                }
                _ => self.plant.axis_accel_in(x, axis).at(u[i])[0],
            };
            let nominal = self.nominal.axis_accel_in(x, axis).at(u[i])[0];
            axis.position_sign() * self.plant.radius() * (plant - nominal)
        }))
    }

    /// The residual the observer's RBF network had learned at `record`'s instant, as an
    /// output acceleration, m/s² (zero without it): the controller's `D` less the nominal
    /// model's `D(x̂)`.
    pub fn learned_accel(&self, record: &StepRecord) -> Vector2<f64> {
        record.d - self.nominal.output_dynamics(&record.x_hat).d
    }

    /// What makes this scenario unable to work, said before the run (empty: nothing known).
    pub fn limitations(&self) -> &[super::limitations::Limitation] {
        self.limitations
            .get_or_init(|| super::limitations::of(&self.scenario, self.feasibility()))
    }

    /// The speed governor, when the reference has one.
    pub fn governor(&self) -> Option<&Governor> {
        self.governor.as_ref()
    }

    /// The nominal `J` at the hanging rest state.
    pub fn j_at_rest(&self) -> Vector2<f64> {
        self.j_at_rest
    }

    /// Advances one step. `Ok(false)` once the run is complete; after a divergence every
    /// call returns the same error and the history up to it stays available.
    pub fn step(&mut self) -> Result<bool, SimError> {
        if let Some(err) = &self.failure {
            return Err(err.clone());
        }
        if self.step >= self.total_steps {
            return Ok(false);
        }
        let dt = self.scenario.dt_secs;
        let last = self.history.last();
        let u = last.map_or(Torque::zeros(), |r| r.torque);
        let distance = last.map_or(0.0, |r| r.error.norm());
        let y_start = self.y;
        let plant = self.plant;
        let x_next = match &self.world {
            None => {
                let k1 = model::derivative_from(&self.x, &self.plant_at_x.accel, &u);
                let x_next = rk4_step_from(&self.x, k1, dt, |x, _| plant.derivative(x, &u));
                self.plant_at_x = plant.pair_accel(&x_next);
                x_next
            }
            Some(world) => {
                let push = world.push_over(self.time(), dt);
                rk4_step(&self.x, dt, |x, _| world.derivative(&plant, x, &u, push))
            }
        };
        self.noise.advance();
        let y_end = self.measurement(&x_next);
        match &mut self.sampler {
            None => self.observer.advance(&ObserverStep {
                y_start: &y_start,
                y_end: &y_end,
                u: &u,
                dt,
                plant_next: &x_next,
            }),
            Some(sampler) => {
                if let Some(period) = sampler.observe(self.step + 1, &y_end, &u, dt) {
                    self.observer.advance(&ObserverStep {
                        y_start: &period.start,
                        y_end: &period.end,
                        u: &period.torque,
                        dt: period.dt_secs,
                        plant_next: &x_next,
                    });
                }
            }
        }
        if let Some(governor) = &mut self.governor {
            governor.advance(dt, distance);
        }
        let t = self.time();
        if let Some(drive) = &mut self.drive {
            drive.advance(t, dt, &self.scenario.reference.drive.commands);
        }
        self.step += 1;
        if let Some(cause) = self
            .divergence(&x_next, "plant")
            .or_else(|| self.divergence(self.observer.estimate(), "estimate"))
        {
            let t_secs = self.time();
            self.monitor.push(
                t_secs,
                EventKind::Diverged {
                    cause: cause.clone(),
                },
            );
            let err = SimError::Diverged { t_secs, cause };
            self.failure = Some(err.clone());
            return Err(err);
        }
        self.x = x_next;
        self.y = y_end;
        self.sample();
        Ok(self.step < self.total_steps)
    }

    /// Moves drive mode's stick now, from the current step on: the move joins the scenario's
    /// commands, so a replay of the scenario repeats it exactly, and takes over from any
    /// recorded moves later than now (a replayed drive goes on as the stick says). A stick no
    /// longer than 1; repeating the stick in force records nothing.
    pub fn steer(&mut self, stick: [f64; 2]) -> Result<(), SimError> {
        if self.drive.is_none() {
            return Err(SimError::invalid(
                "reference.shape",
                "not driven",
                "the driven shape (the stick steers nothing else)",
            ));
        }
        let [x, y] = stick;
        if !(x.is_finite() && y.is_finite() && (x * x + y * y).sqrt() <= 1.0 + 1e-9) {
            return Err(SimError::invalid(
                "reference.drive.commands",
                format!("a stick [{x}, {y}]"),
                "sticks no longer than 1",
            ));
        }
        let time_secs = self.time();
        let commands = &mut self.scenario.reference.drive.commands;
        let taken = commands.partition_point(|c| c.time_secs <= time_secs);
        let in_force = commands[..taken].last().map_or([0.0; 2], |c| c.stick);
        let replaces = commands[..taken].last().map(|c| c.time_secs) == Some(time_secs);
        if taken >= MAX_COMMANDS && !replaces && stick != in_force {
            return Err(SimError::invalid(
                "reference.drive.commands",
                format!("{taken} stick moves"),
                format!("at most {MAX_COMMANDS} stick moves a run"),
            ));
        }
        commands.truncate(taken);
        if stick == in_force {
            return Ok(());
        }
        match commands.last_mut() {
            // A second move within the step replaces the first.
            Some(last) if last.time_secs == time_secs => last.stick = stick,
            _ => commands.push(DriveCommand { time_secs, stick }),
        }
        Ok(())
    }

    /// The stick's desired point, in drive mode.
    pub fn drive(&self) -> Option<&Drive> {
        self.drive.as_ref()
    }

    /// Applies new controller settings from the current step on (the history keeps the old
    /// ones): gains, ζ, switching, torque limit, safety. Validated like the whole scenario.
    pub fn set_controller(&mut self, config: ControllerConfig) -> Result<(), SimError> {
        let mut scenario = self.scenario.clone();
        scenario.controller = config;
        scenario.validate()?;
        self.scenario = scenario;
        self.controller = control::build(&config, &self.nominal, self.scenario.max_tilt_rad);
        self.limitations = OnceLock::new();
        Ok(())
    }

    /// Applies a new metrics window and threshold.
    pub fn set_metrics(&mut self, config: super::scenario::MetricsConfig) -> Result<(), SimError> {
        let mut scenario = self.scenario.clone();
        scenario.metrics = config;
        scenario.validate()?;
        self.scenario = scenario;
        Ok(())
    }

    /// Runs to the end. The error is the divergence, if one stopped the run.
    pub fn run_to_end(&mut self) -> Result<(), SimError> {
        while self.step()? {}
        Ok(())
    }

    /// Metrics of the history so far.
    pub fn metrics(&self) -> Metrics {
        Metrics::compute(
            &self.history,
            &self.monitor,
            &self.scenario.metrics,
            self.scenario.dt_secs,
            self.failure.is_none() && self.is_done(),
        )
    }

    /// `y = C x` (eq. 22) with the current position noise on θ and φ.
    fn measurement(&self, x: &State) -> super::observer::Output {
        let mut y = measure(x);
        let noise = self.noise.current();
        y[0] += noise[0];
        y[2] += noise[1];
        y
    }

    /// Samples the current instant: reference, estimate, control, saturation; records it.
    fn sample(&mut self) {
        let t = self.time();
        let x_hat = *self.observer.estimate();
        let rho_nom = self.nominal.radius();
        let nominal = match self.observer.nominal_at_estimate() {
            Some(at) => *at,
            None => self.nominal.pair_accel(&x_hat),
        };
        let mut dynamics = nominal.accel.output_dynamics(rho_nom);
        let shell_residual = self.observer.shell_residual();
        let residual = Vector2::from(
            Axis::BOTH.map(|axis| axis.position_sign() * rho_nom * shell_residual[axis.index()]),
        );
        dynamics.d += residual;
        let progress_secs = self.governor.as_ref().map_or(t, Governor::progress_secs);
        let (raw, path, reference) = match &self.drive {
            // The scenario's rules keep the soft start and the governor off a driven run.
            Some(drive) => {
                let point = drive.sample();
                (point, point, point)
            }
            None => {
                let raw = self.reference.path(progress_secs);
                let path = self.governor.as_ref().map_or(raw, |g| g.governed(&raw));
                (raw, path, self.reference.blend(t, path))
            }
        };
        let position = model::position(&self.x, self.plant.radius());
        // The robot follows the desired point: the search starts at its progress.
        let path_distance_m = self.path_distance.distance(position, progress_secs, &raw);
        let input = ControlInput {
            reference,
            position: model::position(&x_hat, rho_nom),
            velocity: model::velocity(&x_hat, rho_nom),
            dynamics,
            residual,
            tilt: model::tilts(&x_hat),
            tilt_rate: model::tilt_rates(&x_hat),
            nominal,
        };
        let update = self
            .sampler
            .as_ref()
            .is_none_or(|sampler| sampler.is_update(self.step));
        let out = match self.held {
            Some(held) if !update => held,
            _ => self.controller.control(&input),
        };
        if self.sampler.is_some() {
            self.held = Some(out);
        }
        let limit = self.scenario.controller.torque_limit_nm;
        let demand = out.commanded.map(|u| u.clamp(-limit, limit));
        let torque = match &mut self.motor {
            None => demand,
            Some(motor) => motor.deliver(demand, &self.x),
        };
        let j_min = self.scenario.controller.safety.j_min;
        // J near zero is an event only for a law that divides by it.
        let divides_by_j = self.scenario.controller.kind.divides_by_j();
        let record = StepRecord {
            t_secs: t,
            x: self.x,
            x_hat,
            position,
            position_hat: input.position,
            reference_pos: reference.pos,
            reference_vel: reference.vel,
            path_pos: path.pos,
            progress_secs,
            path_distance_m,
            error: input.error(),
            error_rate: input.error_rate(),
            surface: out.surface,
            lyapunov: out.lyapunov,
            torque_cmd: out.commanded,
            torque,
            d: dynamics.d,
            j: dynamics.j,
            flags: StepFlags {
                saturated: [0, 1].map(|i| out.commanded[i].abs() > limit),
                j_guard: out.safety.j_guard,
                accel_clip: out.safety.accel_clip,
                j_near_zero: [0, 1].map(|i| divides_by_j && dynamics.j[i].abs() < j_min),
            },
        };
        self.monitor.observe(&record);
        self.history.push(record);
    }

    /// Why `x` means the run has diverged, if it does.
    fn divergence(&self, x: &State, what: &str) -> Option<String> {
        const NAMES: [&str; 8] = ["θ", "θ̇", "α", "α̇", "φ", "φ̇", "β", "β̇"];
        let max_rate = MAX_RATE_RAD_PER_STEP / self.scenario.dt_secs;
        let within = |pair: &[f64]| pair[0].abs() <= MAX_ANGLE_RAD && pair[1].abs() <= max_rate;
        if x.as_slice().chunks_exact(2).all(within) {
            return None;
        }
        x.iter().enumerate().find_map(|(i, &v)| {
            let is_rate = i % 2 == 1;
            let limit = if is_rate { max_rate } else { MAX_ANGLE_RAD };
            if !v.is_finite() {
                Some(format!("{what} {} is not finite", NAMES[i]))
            } else if v.abs() > limit {
                let unit = if is_rate { "rad/s" } else { "rad" };
                let why = if is_rate {
                    " (the step no longer resolves the motion)"
                } else {
                    ""
                };
                Some(format!(
                    "{what} {} = {v:.4e} {unit} exceeds {limit} {unit}{why}",
                    NAMES[i]
                ))
            } else {
                None
            }
        })
    }
}
